within QuadrotorOF;
model PlanarQuadrotor "Planar quadrotor: the vertical model plus a horizontal x axis with its own wind and gust (exported as FMU)"
  extends VerticalQuadrotor;
  parameter Real x0(unit="m") = 0 "Initial horizontal position";
  parameter Real vx0(unit="m/s") = 0 "Initial horizontal velocity";
  parameter Real wind_x_mean(unit="m/s") = 0 "Mean horizontal wind velocity";
  parameter Real gust_x_amplitude(unit="m/s") = 0 "Amplitude of the horizontal gust";
  parameter Real gust_x_frequency(unit="rad/s") = 1 "Angular frequency of the horizontal gust";
  input Real thrust_x(unit="N") "Commanded horizontal force u_x' (no efficiency loss)";
  output Real x(unit="m") "Horizontal position";
  output Real vx(unit="m/s") "Horizontal velocity";
  output Real ax(unit="m/s2") "Horizontal acceleration";
  output Real v_air_x(unit="m/s") "Horizontal air velocity relative to the body, v_wind_x - vx";
  Blocks.PointMassAxis axis_x(mass=m, gravity=0, s_start=x0, v_start=vx0) "Horizontal point-mass dynamics (no gravity)";
  Blocks.Wind wind_x(mean=wind_x_mean, amplitude=gust_x_amplitude, frequency=gust_x_frequency) "Horizontal wind with gust";
  Blocks.Drag drag_x(density=rho, drag_coefficient=C_D, area=A) "Horizontal aerodynamic drag";
equation
  drag_x.v = axis_x.v;
  drag_x.v_wind = wind_x.v_wind;
  axis_x.f = thrust_x + drag_x.f;
  x = axis_x.s;
  vx = axis_x.v;
  ax = axis_x.a;
  v_air_x = drag_x.v_air;
  annotation (
    experiment(StartTime=0, StopTime=20, Tolerance=1e-10, Interval=0.01),
    Documentation(info="<html>
<p>The x and z axes of the paper's appendix: the vertical axis of
<a href=\"modelica://QuadrotorOF.VerticalQuadrotor\">VerticalQuadrotor</a> and
<code>m der(vx) = thrust_x + f_Dx</code>, <code>der(x) = vx</code>, with
<code>f_Dx = 1/2 rho C_D A v_air_x |v_air_x|</code>,
<code>v_air_x = wind_x - vx</code> and
<code>wind_x = wind_x_mean + gust_x_amplitude sin(gust_x_frequency time)</code>.
The horizontal thrust has no efficiency loss and the x axis no gravity.</p>
</html>"));
end PlanarQuadrotor;
