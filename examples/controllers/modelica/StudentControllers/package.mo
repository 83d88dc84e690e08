within;
package StudentControllers "A student's controllers for the KAXAN, built on the KaxanROV library"
  annotation(version = "1.0.0", uses(KaxanROV(version = "0.2.0")), Documentation(info="<html>
<p>A worked example of a controller written in Modelica: extend
<code>KaxanROV.Control.Interfaces.Controller</code>, give the four thruster outputs an equation
each, and build the FMU with</p>
<pre>kaxan build --source examples/controllers/modelica/StudentControllers/package.mo \\
            --model StudentControllers.SlidingModeDepth --out out/</pre>
<p>(README.md, \"Controllers\"). The library is found on rumoca's source path; nothing here is
copied from it.</p>
</html>"));
end StudentControllers;
