within KaxanROV.Control;
package Interfaces "The controller interface: what a controller FMU may read and what it writes"
  annotation(Documentation(info="<html>
<p><code>Controller</code> is the one written-down interface of a KAXAN controller. A controller
FMU exported from it (or made in any other tool with the same variable names) replaces the
vehicle's built-in depth and heading holds in every part of the product: <code>kaxan run
--controller</code>, exercises, sweeps, the thesis tables (README.md, \"Controllers\").</p>
</html>"));
end Interfaces;
