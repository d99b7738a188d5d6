within QuadrotorOF.Examples;
model PlanarDrift "Hovering planar quadrotor carried away by a horizontal wind: vx tends to the wind speed"
  QuadrotorOF.PlanarQuadrotor plant(z0=10, wind_x_mean=2) "Planar quadrotor in a 2 m/s horizontal wind";
  output Real x(unit="m") "Horizontal position";
  output Real vx(unit="m/s") "Horizontal velocity";
  output Real z(unit="m") "Height";
equation
  plant.thrust = plant.m*plant.g;
  plant.thrust_x = 0;
  x = plant.x;
  vx = plant.vx;
  z = plant.z;
  annotation (experiment(StartTime=0, StopTime=20, Tolerance=1e-10, Interval=0.01));
end PlanarDrift;
