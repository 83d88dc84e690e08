within KaxanROV.Examples;
model DepthStep "Thesis test mode: back thrusters 2.5 V, depth hold to 5 m, heading hold to 0 (thesis §3.6.5, ch. 4)"
  parameter Types.Position depthRef = 5 "Desired depth Z_d";
  Vehicles.Kaxan vehicle "The KAXAN with the thesis' 'new' depth gains 65/0/30";
equation
  vehicle.voltageCommand = {2.5, 2.5, 0.0, 0.0};
  vehicle.depthRef = depthRef;
  vehicle.headingRef = 0.0;
  vehicle.depthHoldOn = 1.0;
  vehicle.headingHoldOn = 1.0;
  vehicle.currentSpeed = 0.0;
  vehicle.currentAlpha = 0.0;
  vehicle.currentBeta = 0.0;
  vehicle.thrusterEfficiency = ones(4);
  vehicle.thrusterStuck = zeros(4);
  vehicle.thrusterReversed = zeros(4);
  vehicle.depthBias = 0.0;
  vehicle.headingBias = 0.0;
  vehicle.attachmentForce = zeros(3);
  vehicle.tauExternal = zeros(6);
  annotation(experiment(StopTime = 25, Interval = 0.01, Tolerance = 1e-6),
    Documentation(info="<html>
<p>The thesis' test mode (§3.6.5): Z<sub>d</sub> = 5 m, &psi;<sub>d</sub> = 0, thrusters 1 and 2
at 2.5 V, both controllers on. Look at the depth <code>vehicle.eta[3]</code> against thesis
table 4.4 ('new' controller, Z<sub>d</sub> = 5 m: rise time 0&rarr;100 % 6.79 s, settling time
(&plusmn;5 %) 6.41 s, overshoot 4.01 %): the vertical thruster voltage <code>vehicle.V[4]</code>
is saturated at 5 V for most of the descent (101.6 N), and the derivative term brakes before the
set-point. <code>vehicle.V[3]</code> shows the heading hold countering the yaw moment of the
asymmetric back thrusters. <code>kaxan table44</code> runs this for all depths and both gain
sets.</p>
</html>"));
end DepthStep;
