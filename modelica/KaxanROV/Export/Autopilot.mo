within KaxanROV.Export;
model Autopilot "The thesis' depth and heading PIDs as a controller FMU (Control.Interfaces.Controller)"
  extends Control.Autopilot;
  annotation(experiment(StopTime = 25, Interval = 0.01, Tolerance = 1e-6),
    Documentation(info="<html>
<p><code>Control.Autopilot</code> with its FMI names (<code>fmus/KaxanAutopilot.md</code>): flown
with <code>KaxanROV.fmu</code>'s own holds off (<code>systems/kaxan-autopilot.xml</code>,
<code>kaxan run --controller fmus/KaxanAutopilot.fmu</code>) it is the thesis' controller of
chapters 4 and 5 one communication step behind the vehicle.</p>
</html>"));
end Autopilot;
