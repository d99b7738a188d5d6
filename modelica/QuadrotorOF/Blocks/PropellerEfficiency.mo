within QuadrotorOF.Blocks;
block PropellerEfficiency "Thrust reduction of a propeller by the air flow through it"
  parameter Real slope(unit="s/m") = 0 "Slope b: relative thrust loss per unit air velocity";
  parameter Real offset(unit="N.s/m") = 0 "Offset c: absolute thrust loss per unit air velocity";
  input Real thrust(unit="N") "Commanded thrust";
  input Real v_air(unit="m/s") "Velocity of the air relative to the body";
  output Real thrust_effective(unit="N") "Thrust actually produced";
  Real thrust_available(unit="N") "Thrust after the loss, before the clip at zero";
equation
  thrust_available = thrust - slope*v_air*thrust - offset*v_air;
  thrust_effective = max(thrust_available, 0);
  annotation (Documentation(info="<html>
<p><code>thrust_effective = max(thrust - b v_air thrust - c v_air, 0)</code>, the
actuator-efficiency model of the paper (after Theys et al.). The clip is an event
(<code>max</code>): a simulator switches it where <code>thrust_available</code> crosses zero.</p>
</html>"));
end PropellerEfficiency;
