within QuadrotorOF.Blocks;
block PointMassAxis "Point mass moving along one axis, driven by a force and a constant acceleration field"
  parameter Real mass(unit="kg") = 1 "Mass of the body";
  parameter Real gravity(unit="m/s2") = 0 "Field acceleration along the negative axis direction (gravity on the vertical axis, 0 on a horizontal one)";
  parameter Real s_start(unit="m") = 0 "Initial position";
  parameter Real v_start(unit="m/s") = 0 "Initial velocity";
  input Real f(unit="N") "Total external force along the axis, positive in the axis direction";
  output Real s(unit="m", start=s_start, fixed=true) "Position";
  output Real v(unit="m/s", start=v_start, fixed=true) "Velocity";
  output Real a(unit="m/s2") "Acceleration";
equation
  der(s) = v;
  mass*der(v) = f - mass*gravity;
  a = der(v);
  annotation (Documentation(info="<html>
<p>Newton's second law on one axis: <code>mass der(v) = f - mass gravity</code>,
<code>der(s) = v</code>.</p>
</html>"));
end PointMassAxis;
