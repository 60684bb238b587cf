"""Layer 2, the paper's algorithm as SymPy expressions: spatial algebra (:mod:`.spatial`), the
Newton-Euler forward and backward passes (:mod:`.newton_euler`, §3-§5), the constraint rows of
the contacts (:mod:`.contacts`, §6.2), couplings and loops, the choice of the independent
velocities (:mod:`.partition`), both reductions on the kernel of the constraints (:mod:`.reduction`,
dense, eqs. 13-16; :mod:`.tree_reduction`, by the tree), and their assembly into the functions the
C computes (:mod:`.dynamics`). It reads the model layer and knows nothing of C."""
