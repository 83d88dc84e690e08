within KaxanROV.Examples;
model ConstantThrust "Constant 2.5 V on the two back thrusters, no holds (thesis §3.6.6, 'Constant force')"
  Vehicles.Kaxan vehicle "The KAXAN";
equation
  vehicle.voltageCommand = {2.5, 2.5, 0.0, 0.0};
  vehicle.depthRef = 0.0;
  vehicle.headingRef = 0.0;
  vehicle.depthHoldOn = 0.0;
  vehicle.headingHoldOn = 0.0;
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
<p>Thesis §3.6.6 (figs. 3.48-3.50): thrusters 1 and 2 at 2.5 V give 2 &times; 11.49 N
(eq. 3.13). Look at <code>vehicle.nu[1]</code>: the surge speed rises to the terminal value where
thrust equals damping, -(X<sub>u</sub> u + X<sub>u|u|</sub> u|u|) = 22.97 N
(&asymp; 0.3 m/s with the default damping). Because the two thrusters are not symmetric about the
centre line (r<sub>1y</sub> = -0.175 m, r<sub>2y</sub> = 0.215 m) there is a yaw moment
-0.04 &times; 11.49 = -0.46 N&middot;m and the heading <code>vehicle.eta[6]</code> slowly turns
negative; the thrusters sit 0.1 m above the centre of gravity, so the vehicle pitches bow-down
by &theta; &asymp; -2.30 N&middot;m / (W&middot;BG) = -0.043 rad.</p>
</html>"));
end ConstantThrust;
