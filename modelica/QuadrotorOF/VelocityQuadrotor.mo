within QuadrotorOF;
model VelocityQuadrotor "Velocity-commanded vertical quadrotor: the AR drone's onboard vertical velocity loop on the point mass with drag, wind, gusts and propeller efficiency (exported as FMU)"
  parameter Real m(unit="kg", min=1e-3) = 0.42 "Mass of the quadrotor (Parrot AR drone 2.0 with indoor hull; at least a gram: the dynamics divide by it)";
  parameter Real g(unit="m/s2") = 9.81 "Gravitational acceleration";
  parameter Real rho(unit="kg/m3", min=0) = 1.204 "Air density";
  parameter Real C_D(unit="1", min=0) = 0.25 "Drag coefficient";
  parameter Real A(unit="m2", min=0) = 0.25 "Reference area for drag";
  parameter Real wind_mean(unit="m/s") = 0 "Mean vertical wind velocity, up positive";
  parameter Real gust_amplitude(unit="m/s") = 0 "Amplitude W of the vertical gust W sin(a t)";
  parameter Real gust_frequency(unit="rad/s") = 1 "Angular frequency a of the vertical gust";
  parameter Real efficiency_slope(unit="s/m") = 0 "Propeller efficiency slope b";
  parameter Real efficiency_offset(unit="N.s/m") = 0 "Propeller efficiency offset c";
  parameter Real tau(unit="s", min=1e-3) = 0.3 "Time constant of the onboard vertical velocity loop, tau dvz/dt = vz_cmd - vz (an assumption, see the documentation)";
  parameter Real vz_integral_gain(unit="1/s2", min=0) = 0 "Integral gain k_i of the onboard velocity loop (0: proportional, the first-order response; > 0: second order with overshoot)";
  parameter Real vz_cmd_max(unit="m/s", min=0) = 0.75 "Saturation of the vertical velocity command, |vz_cmd| <= vz_cmd_max (the paper's 0.75 m/s)";
  parameter Real thrust_min(unit="N") = 0 "Smallest rotor thrust (the rotors do not reverse)";
  parameter Real thrust_max(unit="N") = 8.2 "Largest rotor thrust (about twice the weight m g of the default mass)";
  parameter Real z0(unit="m", min=1e-3) = 3.5 "Initial height (above the ground: there is no ground model, and theta = v/z needs z > 0)";
  parameter Real vz0(unit="m/s") = 0 "Initial vertical velocity";
  input Real vz_cmd(unit="m/s") "Commanded vertical velocity v_z' (the efference copy), up positive";
  output Real z(unit="m") "Height above the ground, up positive";
  output Real vz(unit="m/s") "Vertical velocity, up positive";
  output Real az(unit="m/s2") "Vertical acceleration";
  output Real v_air(unit="m/s") "Vertical air velocity relative to the body, v_wind - vz";
  output Real vz_cmd_limited(unit="m/s") "Vertical velocity command after the saturation at vz_cmd_max";
  output Real thrust(unit="N") "Thrust commanded by the onboard velocity loop";
  output Real thrust_effective(unit="N") "Thrust after the propeller efficiency loss";
  Blocks.PointMassAxis axis(mass=m, gravity=g, s_start=z0, v_start=vz0) "Vertical point-mass dynamics";
  Blocks.Wind wind(mean=wind_mean, amplitude=gust_amplitude, frequency=gust_frequency) "Vertical wind with gust";
  Blocks.Drag drag(density=rho, drag_coefficient=C_D, area=A) "Vertical aerodynamic drag";
  Blocks.PropellerEfficiency propeller(slope=efficiency_slope, offset=efficiency_offset) "Propeller efficiency loss";
  Blocks.VelocityLoop onboard(mass=m, gravity=g, time_constant=tau, integral_gain=vz_integral_gain, v_cmd_max=vz_cmd_max, force_min=thrust_min, force_max=thrust_max) "Onboard vertical velocity loop";
equation
  onboard.v_cmd = vz_cmd;
  onboard.v = axis.v;
  drag.v = axis.v;
  drag.v_wind = wind.v_wind;
  propeller.thrust = onboard.thrust;
  propeller.v_air = drag.v_air;
  axis.f = propeller.thrust_effective + drag.f;
  z = axis.s;
  vz = axis.v;
  az = axis.a;
  v_air = drag.v_air;
  vz_cmd_limited = onboard.v_cmd_limited;
  thrust = onboard.thrust;
  thrust_effective = propeller.thrust_effective;
  annotation (
    experiment(StartTime=0, StopTime=20, Tolerance=1e-10, Interval=0.01),
    Documentation(info="<html>
<p>The Parrot AR drone 2.0 of the paper's robot experiments is not thrust-controlled: its
firmware closes a vertical velocity loop on board (with its own sonar and IMU) and takes a
vertical velocity command <code>v_z'</code> from the offboard laptop. This model puts that
loop inside the plant, so that the master drives the FMU with the velocity command:</p>
<pre>
vz_cmd_limited   = min(max(vz_cmd, -vz_cmd_max), vz_cmd_max)
thrust           = min(max(m (g + (vz_cmd_limited - vz)/tau), thrust_min), thrust_max)
thrust_effective = max(thrust - efficiency_slope v_air thrust - efficiency_offset v_air, 0)
m der(vz)        = thrust_effective + f_D - m g,     der(z) = vz
</pre>
<p>with <code>v_air = wind - vz</code>, <code>wind = wind_mean + gust_amplitude
sin(gust_frequency time)</code> and <code>f_D = 1/2 rho C_D A v_air |v_air|</code>, the same
blocks as <code>VerticalQuadrotor</code>. Without drag, losses and active limits the
velocity follows <code>tau der(vz) = vz_cmd - vz</code>; drag leaves a steady velocity
error of <code>tau f_D/m</code> (the onboard loop is proportional only). With
<code>vz_integral_gain = k_i &gt; 0</code> (default 0) the onboard loop adds
<code>m k_i int(vz_cmd_limited - vz) dt</code> to the thrust: a proportional-integral loop whose
response <code>(s/tau + k_i)/(s^2 + s/tau + k_i)</code> overshoots, used to test whether an
onboard loop that overshoots changes the height-gain line.</p>
<p><b>Choices.</b> <code>m = 0.42 kg</code> is the AR drone 2.0 with its indoor hull.
<code>tau = 0.3 s</code> is an assumption, not a measured value: the onboard loop must be
much faster than the offboard loop it serves (whose delay is 1-1.5 s) and cannot be much
faster than its sensors and rotors allow (sonar updates every few tens of milliseconds,
rotor speed responds in tens of milliseconds), so a response in a few tenths of a second is
the plausible range; the analysis of the loop reports how the critical gain depends on
<code>tau</code>. The saturation <code>vz_cmd_max = 0.75 m/s</code> is the paper's; it sits in
the plant because it is a property of the command interface: any tool driving this FMU
meets it, and a controller that needs the saturated command for its efference copy reads
the same parameter. <code>thrust_min = 0</code> (rotors do not reverse) and
<code>thrust_max = 8.2 N</code> (a thrust-to-weight ratio of about 2 for the default mass,
an assumption typical of small quadrotors): with <code>|vz_cmd| &lt;= 0.75 m/s</code> and
<code>tau = 0.3 s</code> the loop asks for at most <code>m (g +- 1.5/0.3)</code>, that is
0.49 to 1.51 times the weight, so neither limit is active in hover, landing or an
oscillation at the saturation unless wind or gusts push the vehicle.</p>
<p>There is no ground model: a master stops the simulation at <code>z &lt;= 0</code>.</p>
</html>"));
end VelocityQuadrotor;
