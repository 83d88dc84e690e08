within KaxanROV;
package Functions "Kinematic, kinetic, thruster and control functions (thesis ch. 2 and §3.5)"
  annotation(Documentation(info="<html>
<p>Pure functions used by the blocks. Each implements one numbered equation of the thesis
(<i>Towards the development of a virtual environment for operators training for the ROV KAXAN
from CIDESI</i>) or of Fossen, <i>Guidance and Control of Ocean Vehicles</i> (1994), and is
written in the subset of Modelica that rumoca 0.10.2 translates to C: matrices are returned as
array literals built element by element (no <code>zeros()</code>, no slices, no indexed
assignment of matrix elements inside a function), and every relation on a continuous value is
wrapped in <code>noEvent</code>.</p>
</html>"));
end Functions;
