within QuadrotorOF.Blocks;
block VelocityLoop "Onboard vertical velocity loop: first-order velocity response realised as a thrust, with command and thrust limits"
  parameter Real mass(unit="kg") = 0.42 "Mass the onboard loop assumes for its gravity feed-forward and gain";
  parameter Real gravity(unit="m/s2") = 9.81 "Gravitational acceleration the onboard loop compensates";
  parameter Real time_constant(unit="s") = 0.3 "Time constant tau of the velocity response tau dv/dt = v_cmd - v";
  parameter Real v_cmd_max(unit="m/s") = 0.75 "Largest accepted velocity command magnitude (commands are saturated to +-v_cmd_max)";
  parameter Real force_min(unit="N") = 0 "Smallest thrust the rotors produce";
  parameter Real force_max(unit="N") = 8.2 "Largest thrust the rotors produce";
  parameter Real integral_gain(unit="1/s2") = 0 "Integral gain k_i of the velocity error (0: proportional only, the first-order response)";
  input Real v_cmd(unit="m/s") "Commanded velocity";
  input Real v(unit="m/s") "Velocity of the body (the onboard estimate, taken as exact)";
  output Real v_cmd_limited(unit="m/s") "Velocity command after the saturation";
  output Real thrust(unit="N") "Thrust commanded by the onboard loop, within the thrust limits";
  Real error_integral(unit="m", start=0, fixed=true) "Integral of the velocity error v_cmd_limited - v (acts only with integral_gain > 0)";
equation
  v_cmd_limited = min(max(v_cmd, -v_cmd_max), v_cmd_max);
  der(error_integral) = v_cmd_limited - v;
  thrust = min(max(mass*(gravity + (v_cmd_limited - v)/time_constant + integral_gain*error_integral), force_min), force_max);
  annotation (Documentation(info="<html>
<p><code>v_cmd_limited = min(max(v_cmd, -v_cmd_max), v_cmd_max)</code>,
<code>thrust = min(max(mass (gravity + (v_cmd_limited - v)/time_constant), force_min), force_max)</code>:
a proportional velocity loop with gravity feed-forward. On a point mass of the same
mass and without other forces it gives the first-order response
<code>time_constant der(v) = v_cmd_limited - v</code> while the thrust stays within
its limits. With <code>integral_gain = k_i &gt; 0</code> the loop is proportional-integral,
<code>thrust = mass (gravity + (v_cmd_limited - v)/time_constant + k_i int(v_cmd_limited - v) dt)</code>,
and the response is second order, <code>v/v_cmd = (s/time_constant + k_i)/(s^2 + s/time_constant + k_i)</code>,
which overshoots.</p>
</html>"));
end VelocityLoop;
