within QuadrotorOF.Examples;
model Hover "Hover in still air: the thrust m g balances gravity and the height stays at z0"
  QuadrotorOF.VerticalQuadrotor plant(z0=5) "Vertical quadrotor";
  output Real z(unit="m") "Height";
  output Real vz(unit="m/s") "Vertical velocity";
equation
  plant.thrust = plant.m*plant.g;
  z = plant.z;
  vz = plant.vz;
  annotation (experiment(StartTime=0, StopTime=10, Tolerance=1e-10, Interval=0.01));
end Hover;
