# The free bicycle of the paper's section 7.3 (after Meijaard et al. 2007): thrown at V0y = 4.6 m/s
# with a roll rate of 0.5 rad/s, no torques; it stabilises itself (paper Figs. 4-8).
name: free_bicycle
description: Passive asymptotic stabilisation of the benchmark bicycle (paper section 7.3)
model: ../models/bicycle_benchmark.yaml
initial: {V0y: 4.6, Omega0y: 0.5}
duration: 10
step: 0.005
stepper: abm
