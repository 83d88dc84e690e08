within KaxanROV.Interfaces;
connector RealOutput = output Real "Real output signal"
  annotation(Documentation(info="<html><p>Real output signal connector (as
<code>Modelica.Blocks.Interfaces.RealOutput</code>).</p></html>"));
