within KaxanROV.Examples;
model HeadingHold "Heading hold at 5 deg with the back thrusters at 2.5 V, reference given 360 deg off (thesis ch. 5, wrap-around)"
  constant Real pi = 3.141592653589793 "pi";
  Vehicles.Kaxan vehicle(eta2_start = {0.0, 0.0, 5*pi/180}) "The KAXAN starting at psi = 5 deg";
equation
  vehicle.voltageCommand = {2.5, 2.5, 0.0, 0.0};
  vehicle.depthRef = 0.0;
  vehicle.headingRef = 5*pi/180 - 2*pi;
  vehicle.depthHoldOn = 0.0;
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
<p>Thesis ch. 5 tuning conditions: &psi;(0) = &psi;<sub>d</sub> = 5&deg;, thrusters 1 and 2 at
2.5 V, depth hold off, gains 250/300/50. The back thrusters' yaw moment pushes &psi; negative;
look at <code>vehicle.eta[6]</code>: a small undershoot (thesis table 5.3: -2.58 % of 5&deg;) and
recovery within a few seconds by the integral action.</p>
<p>The reference is given as 5&deg; - 360&deg;. With the thesis' unwrapped error
&epsilon; = &psi;<sub>d</sub> - &psi; the controller would try to turn a full revolution; with the
wrapped error of <code>Control.HeadingHold</code> it holds 5&deg; (look at
<code>vehicle.headingControl.controller.e</code>, which stays near 0).</p>
</html>"));
end HeadingHold;
