within QuadrotorOF.Blocks;
block Drag "Quadratic aerodynamic drag from the air velocity relative to the body"
  parameter Real density(unit="kg/m3") = 1.204 "Air density rho";
  parameter Real drag_coefficient(unit="1") = 0.25 "Drag coefficient C_D";
  parameter Real area(unit="m2") = 0.25 "Reference area A";
  input Real v(unit="m/s") "Velocity of the body";
  input Real v_wind(unit="m/s") "Velocity of the wind";
  output Real v_air(unit="m/s") "Velocity of the air relative to the body";
  output Real f(unit="N") "Drag force on the body, positive in the axis direction";
  Real speed(unit="m/s") "Air speed |v_air|, a switched branch whose event indicator is v_air";
equation
  v_air = v_wind - v;
  speed = 2*max(v_air, 0) - v_air;
  f = 0.5*density*drag_coefficient*area*v_air*speed;
  annotation (Documentation(info="<html>
<p><code>f = 1/2 rho C_D A v_air |v_air|</code> with <code>v_air = v_wind - v</code>
(the paper's equation for <code>f_D</code>, sign(v_air) v_air^2 written as
v_air |v_air|). The air speed <code>|v_air| = 2 max(v_air, 0) - v_air</code> is one
<code>max</code>, an event like the thrust clip: its argument <code>v_air</code> is the event
indicator, so a simulator switches the branch where the air velocity changes sign (the
drag's second derivative jumps there) instead of integrating across the kink.</p>
</html>"));
end Drag;
