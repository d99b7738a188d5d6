within QuadrotorOF;
model VerticalQuadrotor "Vertical quadrotor: point mass on the z axis with drag, wind, gusts and propeller efficiency (exported as FMU)"
  parameter Real m(unit="kg", min=1e-3) = 1 "Mass of the quadrotor (at least a gram: the dynamics divide by it)";
  parameter Real g(unit="m/s2") = 9.81 "Gravitational acceleration";
  parameter Real rho(unit="kg/m3", min=0) = 1.204 "Air density";
  parameter Real C_D(unit="1", min=0) = 0.25 "Drag coefficient";
  parameter Real A(unit="m2", min=0) = 0.25 "Reference area for drag";
  parameter Real wind_mean(unit="m/s") = 0 "Mean vertical wind velocity, up positive";
  parameter Real gust_amplitude(unit="m/s") = 0 "Amplitude W of the vertical gust W sin(a t)";
  parameter Real gust_frequency(unit="rad/s") = 1 "Angular frequency a of the vertical gust";
  parameter Real efficiency_slope(unit="s/m") = 0 "Propeller efficiency slope b";
  parameter Real efficiency_offset(unit="N.s/m") = 0 "Propeller efficiency offset c";
  parameter Real thrust_min(unit="N") = 0 "Smallest thrust produced: 0 is the paper's max{..., 0} (the rotors do not reverse); -1e9 removes the clip";
  parameter Real z0(unit="m", min=1e-3) = 10 "Initial height (above the ground: there is no ground model, and theta = v/z needs z > 0)";
  parameter Real vz0(unit="m/s") = 0 "Initial vertical velocity";
  input Real thrust(unit="N") "Commanded upward thrust u_z' (the efference copy)";
  output Real z(unit="m") "Height above the ground, up positive";
  output Real vz(unit="m/s") "Vertical velocity, up positive";
  output Real az(unit="m/s2") "Vertical acceleration";
  output Real v_air(unit="m/s") "Vertical air velocity relative to the body, v_wind - vz";
  output Real thrust_effective(unit="N") "Thrust after the propeller efficiency loss";
  Blocks.PointMassAxis axis(mass=m, gravity=g, s_start=z0, v_start=vz0) "Vertical point-mass dynamics";
  Blocks.Wind wind(mean=wind_mean, amplitude=gust_amplitude, frequency=gust_frequency) "Vertical wind with gust";
  Blocks.Drag drag(density=rho, drag_coefficient=C_D, area=A) "Vertical aerodynamic drag";
  Blocks.PropellerEfficiency propeller(slope=efficiency_slope, offset=efficiency_offset, floor=thrust_min) "Propeller efficiency loss";
equation
  drag.v = axis.v;
  drag.v_wind = wind.v_wind;
  propeller.thrust = thrust;
  propeller.v_air = drag.v_air;
  axis.f = propeller.thrust_effective + drag.f;
  z = axis.s;
  vz = axis.v;
  az = axis.a;
  v_air = drag.v_air;
  thrust_effective = propeller.thrust_effective;
  annotation (
    experiment(StartTime=0, StopTime=20, Tolerance=1e-10, Interval=0.01),
    Documentation(info="<html>
<p><code>m der(vz) = thrust_effective + f_D - m g</code>, <code>der(z) = vz</code>, with
<code>v_air = wind - vz</code>, <code>wind = wind_mean + gust_amplitude sin(gust_frequency time)</code>,
<code>f_D = 1/2 rho C_D A v_air |v_air|</code> and
<code>thrust_effective = max(thrust - efficiency_slope v_air thrust - efficiency_offset v_air, thrust_min)</code>.
The mass must be positive (the exported FMUs refuse <code>m = 0</code>, where the equations are
singular); density, drag coefficient and area are not negative. The clip of the thrust at <code>thrust_min</code> (default 0)
is an event: the FMUs declare its argument <code>propeller.thrust_available</code> as event
indicator.
There is no ground model: a master stops the simulation at <code>z &lt;= 0</code>.</p>
</html>"));
end VerticalQuadrotor;
