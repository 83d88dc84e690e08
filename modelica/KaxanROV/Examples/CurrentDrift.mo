within KaxanROV.Examples;
model CurrentDrift "Unpowered vehicle drifting in a 0.3 m/s current that veers from north to east (thesis §2.4, §6.1)"
  constant Real pi = 3.141592653589793 "pi";
  parameter Types.Velocity speed = 0.3 "Current speed V_c";
  Vehicles.Kaxan vehicle "The KAXAN, thrusters off";
equation
  vehicle.voltageCommand = {0.0, 0.0, 0.0, 0.0};
  vehicle.depthRef = 0.0;
  vehicle.headingRef = 0.0;
  vehicle.depthHoldOn = 0.0;
  vehicle.headingHoldOn = 0.0;
  vehicle.currentSpeed = speed;
  vehicle.currentAlpha = 0.0;
  vehicle.currentBeta = pi/2*noEvent(min(1.0, max(0.0, (time - 30)/10)));
  vehicle.thrusterEfficiency = ones(4);
  vehicle.thrusterStuck = zeros(4);
  vehicle.thrusterReversed = zeros(4);
  vehicle.depthBias = 0.0;
  vehicle.headingBias = 0.0;
  vehicle.attachmentForce = zeros(3);
  vehicle.tauExternal = zeros(6);
  annotation(experiment(StopTime = 60, Interval = 0.01, Tolerance = 1e-6),
    Documentation(info="<html>
<p>Thesis §6.1: \"if no external forces are applied to the ROV and the current is working then the
ROV is driven away in the direction of the current\". The current (V<sub>c</sub> = 0.3 m/s,
&alpha; = 0) flows north (&beta; = 0) for 30 s and then veers east within 10 s
(&beta; &rarr; 90&deg;), showing that the current inputs may change during a run. Look at
<code>vehicle.eta[1]</code>, <code>vehicle.eta[2]</code>: the vehicle accelerates to the current
speed with the time scale of (m - X<sub>u&#775;</sub>)/damping and then drifts with it
(&nu;<sub>r</sub> &rarr; 0); and at <code>vehicle.seaCurrent.nu_r</code>.</p>
</html>"));
end CurrentDrift;
