within KaxanROV;
package Interfaces "Signal connectors of the causal blocks"
  annotation(Documentation(info="<html>
<p>Causal signal connectors in the style of <code>Modelica.Blocks.Interfaces</code>, declared
here so the library does not depend on the Modelica Standard Library. Vectors are declared at the
instance, e.g. <code>Interfaces.RealInput nu[6]</code>.</p>
<p>There is no Boolean connector: rumoca 0.10.2's FMI C profile refuses a discrete equation fed
by an input (which is what connecting a Boolean input would create). The enable signals of the
controllers are therefore Real signals, <code>enable &gt; 0.5</code> meaning on; the Boolean
<code>depth_hold</code>/<code>heading_hold</code> inputs of <code>Export.KaxanROV</code> are
converted once at the top level.</p>
</html>"));
end Interfaces;
