within QuadrotorOF.Examples;
model VelocitySine "Velocity-commanded quadrotor following a 1 m/s sinusoidal velocity command that the saturation clips to 0.75 m/s"
  QuadrotorOF.VelocityQuadrotor plant(z0=3.5) "Velocity-commanded quadrotor (AR drone 2.0)";
  output Real z(unit="m") "Height";
  output Real vz(unit="m/s") "Vertical velocity";
  output Real vz_cmd_limited(unit="m/s") "Velocity command after the saturation";
  output Real thrust(unit="N") "Thrust of the onboard velocity loop";
equation
  plant.vz_cmd = sin(0.8*time);
  z = plant.z;
  vz = plant.vz;
  vz_cmd_limited = plant.vz_cmd_limited;
  thrust = plant.thrust;
  annotation (experiment(StartTime=0, StopTime=20, Tolerance=1e-10, Interval=0.01));
end VelocitySine;
