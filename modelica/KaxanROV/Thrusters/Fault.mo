within KaxanROV.Thrusters;
block Fault "Thruster fault injection on the command path: stuck at the last command, reversed wiring"
  constant Types.Time holdTime = 0.02 "Time constant with which the held command follows the command while not stuck";
  Interfaces.RealInput voltageCommand "Control voltage command, V";
  Interfaces.RealInput stuck "> 0.5: the thruster keeps the command it had when it stuck";
  Interfaces.RealInput reversed "> 0.5: the thruster's wiring is reversed (it receives -command)";
  Interfaces.RealOutput voltage "Command delivered to the thruster, V";
  Types.Voltage held(start = 0.0, fixed = true) "The command a stuck thruster keeps";
equation
  der(held) = noEvent(if stuck > 0.5 then 0.0 else (voltageCommand - held)/holdTime);
  voltage = noEvent(if reversed > 0.5 then -1.0 else 1.0)*noEvent(if stuck > 0.5 then held else voltageCommand);
  annotation(Documentation(info="<html>
<p>Faults an instructor can inject during a run. <b>Stuck</b>: the thruster's controller hangs
and keeps the command it last had (a runaway thruster if that was full power); the held value is
a state that follows the command with a 20 ms time constant while the thruster is healthy, so no
event is needed to sample it. <b>Reversed</b>: the thruster gets the command with the opposite
sign (wiring or propeller mounted the wrong way), so it pushes along the other branch of its
asymmetric curve. The efficiency fault (thrust times 0..1) acts on the thrust and is applied in
<code>Vehicles.Kaxan</code>.</p>
</html>"));
end Fault;
