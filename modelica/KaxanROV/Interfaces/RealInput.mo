within KaxanROV.Interfaces;
connector RealInput = input Real "Real input signal"
  annotation(Documentation(info="<html><p>Real input signal connector (as
<code>Modelica.Blocks.Interfaces.RealInput</code>).</p></html>"));
