# A lawn of one hectare (100 m x 100 m) with ten keep-out zones (seven beds, two trees, a
# triangular bed), for the planning and long-mission benchmarks (mower-sim bench-lawn). Its
# whole mission is about 98 hours at 0.1 m/s; --set mower_sim.duration=3600 runs one hour
# (with --stream, in the memory of one chunk).
mower_sim:
  ros__parameters:
    kind: tracking
    duration: 3600.0
trajectory_publisher:
  ros__parameters:
    path: lawn
    lawn:
      boundary: "0 0, 100 0, 100 100, 0 100"
      keep_outs: >-
        10.0 20.1, 13.9 20.1, 13.9 21.6, 10.0 21.6;
        26.0 24.5, 27.9 24.5, 27.9 26.8, 26.0 26.8;
        42.0 23.3, 44.2 23.3, 44.2 25.9, 42.0 25.9;
        58.0 15.3, 61.3 15.3, 61.3 17.9, 58.0 17.9;
        74.0 18.3, 77.4 18.3, 77.4 20.2, 74.0 20.2;
        10.0 59.5, 11.4 59.5, 11.4 61.7, 10.0 61.7;
        42.0 57.8, 44.5 57.8, 44.5 61.7, 42.0 61.7;
        28.50 58.50, 27.75 59.80, 26.25 59.80, 25.50 58.50, 26.25 57.20, 27.75 57.20;
        61.80 66.00, 60.90 67.56, 59.10 67.56, 58.20 66.00, 59.10 64.44, 60.90 64.44;
        74 58, 77 58, 75.5 62
      start_x: 1.0
      start_y: 1.0
      start_yaw: 0.0
sim_plant:
  ros__parameters:
    initial_x: 1.0
    initial_y: 1.0
    initial_yaw: 0.0
