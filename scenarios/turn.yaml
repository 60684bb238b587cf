# The controlled turn of the paper's section 7.3 (Table 2, eqs. 18-23): the steer is driven along
# a smooth slope to r1d and back, the rear wheel held at r3dot_d by a proportional drive torque.
name: turn
description: Controlled turn manoeuvre of the benchmark bicycle (paper section 7.3, Table 2)
model: ../models/bicycle_benchmark.yaml
initial: {V0y: 6.0}                 # r3dot_d * h3
duration: 10
step: 0.005
stepper: abm
constants: {Kps: 10, Kpd: 40, r1d: pi/12, r3dot_d: 20, t1: 0, t2: 1, t3: 1, t4: 2}
functions:
  fs:                               # the slope function, eqs. (20)-(22)
    args: [t, ti, tf]
    piecewise:
      - {if: "t <= ti", then: 0}
      - {if: "t <= tf", then: "(t - ti)/(tf - ti) - sin(2*pi*(t - ti)/(tf - ti))/(2*pi)"}
      - {else: 1}
inputs:
  tau_r1:                           # eqs. (18), (19)
    piecewise:
      - {if: "t <= t3", then: "-Kps*(r1d*fs(t, t1, t2) - r1)"}
      - {else: "-Kps*(r1d*(1 - fs(t, t3, t4)) - r1)"}
  tau_r3: "Kpd*(r3dot_d - r3dot)"   # eq. (23)
