within QuadrotorOF;
package Examples "Example experiments with the quadrotor models (each runs in the tests)"
  annotation (Documentation(info="<html>
<p>Closed experiments: the inputs of the exported models are bound to simple
open-loop thrust (or velocity-command) laws, so that each example can be simulated on its own.</p>
</html>"));
end Examples;
