within ;
package QuadrotorOF "Quadrotor plant for optical-flow landing research (de Croon, stability-based distance estimation)"
  annotation (
    version="1.0.0",
    Documentation(info="<html>
<p>Point-mass quadrotor models with aerodynamic drag, wind, sinusoidal gusts and an
air-flow dependent propeller efficiency, as used in the paper's sections
<em>Dealing with wind</em> and <em>Wind Gusts and Actuator Efficiency</em> and in its
appendix on horizontal motion. The package needs no other library.</p>
<p>The models <code>VerticalQuadrotor</code>, <code>PlanarQuadrotor</code> and
<code>VelocityQuadrotor</code> (the velocity-commanded AR drone of the paper's robot
experiments) are exported as FMUs by <code>pyco build</code>; their names and variable names are the FMUs' public
interface.</p>
</html>"));
end QuadrotorOF;
