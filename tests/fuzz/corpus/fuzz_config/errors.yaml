seed: -1
scenario:
  duration_s: .nan
encounter:
  mode: robots
  gap_m: [10, -10]
? [a, b]
: 1
mpc: 3
backgrund:
  vehicles: 3
