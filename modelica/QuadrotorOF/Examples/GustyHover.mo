within QuadrotorOF.Examples;
model GustyHover "Constant hover thrust in the paper's extreme gusts (W = 4 m/s, a = 1 rad/s, b = c = 0.5)"
  QuadrotorOF.VerticalQuadrotor plant(
    z0=10,
    gust_amplitude=4,
    gust_frequency=1,
    efficiency_slope=0.5,
    efficiency_offset=0.5) "Vertical quadrotor in gusts";
  output Real z(unit="m") "Height";
  output Real vz(unit="m/s") "Vertical velocity";
  output Real thrust_effective(unit="N") "Thrust after the propeller efficiency loss";
equation
  plant.thrust = plant.m*plant.g;
  z = plant.z;
  vz = plant.vz;
  thrust_effective = plant.thrust_effective;
  annotation (experiment(StartTime=0, StopTime=10, Tolerance=1e-10, Interval=0.01));
end GustyHover;
