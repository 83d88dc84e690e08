within KaxanROV;
package Thrusters "Tecnadyne 520/540 thrusters and thrust allocation (thesis §2.3.6, §3.5)"
  annotation(Documentation(info="<html>
<p>The KAXAN has four Tecnadyne brushless DC thrusters (thesis §3.5, fig. 2.2): two model 520
at the back (thrusters 1 and 2, surge and yaw) and two model 540 (thruster 3 lateral, thruster 4
vertical). The thruster blocks map the control voltage to thrust with the thesis' static curves
and an optional first-order lag; <code>Allocation</code> maps the four thrusts to &tau; (eq. 2.17).</p>
</html>"));
end Thrusters;
