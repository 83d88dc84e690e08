within KaxanROV.Examples;
model SeabedLanding "Depth hold aimed 1 m below a 6 m seabed: the vehicle lands and rests on the bottom"
  Vehicles.Kaxan vehicle(site(seabedDepth = 6.0)) "The KAXAN over a 6 m deep seabed";
equation
  vehicle.voltageCommand = {0.0, 0.0, 0.0, 0.0};
  vehicle.depthRef = 7.0;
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
  annotation(experiment(StopTime = 30, Interval = 0.016, Tolerance = 1e-6),
    Documentation(info="<html>
<p>Contact with the seabed (<code>Contact.Seabed</code>, <code>UsersGuide.Contact</code>): the
depth PID asks for 7 m, the seabed is at 6 m. Look at <code>vehicle.eta[3]</code>: the descent
at about 1 m/s stops at 5.75 m (the box's lower face, 0.25 m below the CG, on the bottom) within a
few millimetres, <code>vehicle.altitude</code> settles at -0.5 mm while the saturated PID
(<code>vehicle.V[4]</code> = 5 V) presses the vehicle down with 101.6 N
(<code>vehicle.seabedForce</code>).</p>
</html>"));
end SeabedLanding;
