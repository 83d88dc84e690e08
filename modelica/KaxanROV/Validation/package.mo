within KaxanROV;
package Validation "Benchmarks with known solutions that check the tool chain (thesis §3.4)"
  annotation(Documentation(info="<html>
<p>Models whose exact solution is known, used to check that the Modelica &rarr; FMU &rarr;
importer chain integrates correctly before it is trusted with the vehicle.</p>
</html>"));
end Validation;
