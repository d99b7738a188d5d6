within QuadrotorOF.Blocks;
block PropellerEfficiency "Thrust reduction of a propeller by the air flow through it"
  parameter Real slope(unit="s/m") = 0 "Slope b: relative thrust loss per unit air velocity";
  parameter Real offset(unit="N.s/m") = 0 "Offset c: absolute thrust loss per unit air velocity";
  parameter Real floor(unit="N") = 0 "Smallest thrust produced (0: the rotors do not reverse)";
  input Real thrust(unit="N") "Commanded thrust";
  input Real v_air(unit="m/s") "Velocity of the air relative to the body";
  output Real thrust_effective(unit="N") "Thrust actually produced";
  Real thrust_available(unit="N") "Thrust after the loss, before the clip at the floor";
  Real thrust_margin(unit="N") "Thrust after the loss above the floor (the clip acts where it is negative)";
equation
  thrust_available = thrust - slope*v_air*thrust - offset*v_air;
  thrust_margin = thrust_available - floor;
  thrust_effective = floor + max(thrust_margin, 0);
  annotation (Documentation(info="<html>
<p><code>thrust_effective = max(thrust - b v_air thrust - c v_air, floor)</code>: with
<code>floor = 0</code> the actuator-efficiency model of the paper (after Theys et al.), whose
<code>max{..., 0}</code> keeps the rotors from reversing; a large negative floor removes the clip
(the paper's analysis and its hover simulations have none). The clip is an event
(<code>max</code>): a simulator switches it where <code>thrust_margin = thrust_available - floor</code> crosses zero.</p>
</html>"));
end PropellerEfficiency;
