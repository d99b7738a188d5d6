within QuadrotorOF;
package Blocks "Building blocks of the quadrotor plant: point-mass axis, drag, wind, propeller efficiency, onboard velocity loop"
  annotation (Documentation(info="<html>
<p>Each block declares its interface as plain <code>input Real</code> and
<code>output Real</code> variables, so that the models stay within the Modelica subset
that pymoca translates and load unchanged in OpenModelica or Dymola.</p>
</html>"));
end Blocks;
