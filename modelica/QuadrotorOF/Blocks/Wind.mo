within QuadrotorOF.Blocks;
block Wind "Wind velocity: a mean value plus a sinusoidal gust W sin(a t)"
  parameter Real mean(unit="m/s") = 0 "Mean wind velocity";
  parameter Real amplitude(unit="m/s") = 0 "Gust amplitude W";
  parameter Real frequency(unit="rad/s") = 1 "Gust angular frequency a";
  output Real v_wind(unit="m/s") "Wind velocity";
equation
  v_wind = mean + amplitude*sin(frequency*time);
  annotation (Documentation(info="<html>
<p><code>v_wind = mean + W sin(a t)</code>, the gust model of the paper's section
<em>Wind Gusts and Actuator Efficiency</em>.</p>
</html>"));
end Wind;
