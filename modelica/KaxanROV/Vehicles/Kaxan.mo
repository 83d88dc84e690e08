within KaxanROV.Vehicles;
model Kaxan "CIDESI's KAXAN ROV: 6-DOF dynamics (thesis eq. 2.18), four Tecnadyne thrusters, sea current, depth and heading hold"
  parameter Data.Kaxan data "Vehicle data (default: the KAXAN, Data.Kaxan)";
  parameter Data.TrainingSite site "Seabed, structures and contact properties (default: Data.TrainingSite)";
  parameter Data.Sea sea "Depth profile and random variation of the sea current (default: none, the uniform current alone)";
  // Initial state
  parameter Types.Position eta1_start[3] = {0.0, 0.0, 0.0} "Initial position {x, y, z}";
  parameter Types.Angle eta2_start[3] = {0.0, 0.0, 0.0} "Initial attitude {phi, theta, psi}";

  Interfaces.RealInput voltageCommand[4] "Operator voltages for thrusters 1..4, V";
  Interfaces.RealInput depthRef "Desired depth, m (z down)";
  Interfaces.RealInput headingRef "Desired heading, rad";
  Interfaces.RealInput depthHoldOn "> 0.5: the depth PID drives thruster 4";
  Interfaces.RealInput headingHoldOn "> 0.5: the heading PID drives thruster 3";
  Interfaces.RealInput currentSpeed "Sea-current speed V_c, m/s";
  Interfaces.RealInput currentAlpha "Sea-current angle of attack alpha_c, rad";
  Interfaces.RealInput currentBeta "Sea-current sideslip angle beta_c, rad";
  Interfaces.RealInput thrusterEfficiency[4] "Fault: fraction of the thrust each thruster delivers (1 = healthy, 0 = dead)";
  Interfaces.RealInput thrusterStuck[4] "Fault: > 0.5 = the thruster keeps the command it had";
  Interfaces.RealInput thrusterReversed[4] "Fault: > 0.5 = the thruster receives the command with the opposite sign";
  Interfaces.RealInput depthBias "Fault: bias of the depth sensor the depth PID sees, m";
  Interfaces.RealInput headingBias "Fault: bias of the heading sensor the heading PID sees, rad";
  Interfaces.RealInput attachmentForce[3] "External force at the attachment point (e.g. a tether), NED, N";
  Interfaces.RealInput tauExternal[6] "External loads in the body frame {X, Y, Z, K, M, N} (e.g. a manipulator)";
  Interfaces.RealOutput eta[6] "Position and attitude {x, y, z, phi, theta, psi} (NED)";
  Interfaces.RealOutput nu[6] "Body velocity {u, v, w, p, q, r}";
  Interfaces.RealOutput nuDot[6] "Body acceleration der(nu)";
  Interfaces.RealOutput tau[6] "Thruster forces and moments {X, Y, Z, K, M, N}";
  Interfaces.RealOutput F[4] "Thrusts F1..F4, N";
  Interfaces.RealOutput V[4] "Applied control voltages of thrusters 1..4, V";
  Interfaces.RealOutput altitude "Height of the vehicle's lowest corner above the seabed, m";
  Interfaces.RealOutput seabedForce "Normal force of the seabed on the vehicle, N";
  Interfaces.RealOutput seabedContact "1 while the vehicle touches the seabed, else 0";
  Interfaces.RealOutput structureClearance "Distance to the nearest platform leg, m (1e6: no platform)";
  Interfaces.RealOutput structureForce "Normal force of the platform legs on the vehicle, N";
  Interfaces.RealOutput structureContact "1 while the vehicle touches a platform leg, else 0";
  Interfaces.RealOutput attachmentPosition[3] "Position of the attachment point, NED, m";
  Interfaces.RealOutput attachmentVelocity[3] "Velocity of the attachment point, NED, m/s";
  Interfaces.RealOutput seaCurrentNED[3] "Sea current at the vehicle, NED {north, east, down}, m/s";

  Mechanics.Kinematics kinematics(eta1_start = eta1_start, eta2_start = eta2_start) "der(eta) = J(eta)*nu";
  Mechanics.RigidBody rigidBody(m = data.m, Ix = data.Ix, Iy = data.Iy, Iz = data.Iz, rG = data.rG, X_udot = data.X_udot, Y_vdot = data.Y_vdot, Z_wdot = data.Z_wdot, K_pdot = data.K_pdot, M_qdot = data.M_qdot, N_rdot = data.N_rdot) "M*der(nu) + C_RB(nu)*nu = loads";
  Hydrodynamics.AddedMassCoriolis addedMassCoriolis(X_udot = data.X_udot, Y_vdot = data.Y_vdot, Z_wdot = data.Z_wdot, K_pdot = data.K_pdot, M_qdot = data.M_qdot, N_rdot = data.N_rdot) "-C_A(nu_r)*nu_r";
  Hydrodynamics.Damping damping(X_u = data.X_u, Y_v = data.Y_v, Z_w = data.Z_w, K_p = data.K_p, M_q = data.M_q, N_r = data.N_r, X_uu = data.X_uu, Y_vv = data.Y_vv, Z_ww = data.Z_ww, K_pp = data.K_pp, M_qq = data.M_qq, N_rr = data.N_rr) "-D(nu_r)*nu_r";
  Hydrodynamics.Restoring restoring(m = data.m, g = data.g, rho = data.rho, volume = data.volume, rG = data.rG, rB = data.rB) "-g(eta)";
  Environment.SeaCurrent seaCurrent(sea = sea) "nu_c and nu_r = nu - nu_c";
  Thrusters.Tecnadyne520 backLeftThruster(T = data.thrusterT, deadBand = data.deadBand[1]) "Thruster 1, back left";
  Thrusters.Tecnadyne520 backRightThruster(T = data.thrusterT, deadBand = data.deadBand[2]) "Thruster 2, back right";
  Thrusters.Tecnadyne540 lateralThruster(T = data.thrusterT, deadBand = data.deadBand[3]) "Thruster 3, lateral";
  Thrusters.Tecnadyne540 verticalThruster(T = data.thrusterT, deadBand = data.deadBand[4]) "Thruster 4, vertical";
  Thrusters.Fault backLeftFault "Fault injection of thruster 1";
  Thrusters.Fault backRightFault "Fault injection of thruster 2";
  Thrusters.Fault lateralFault "Fault injection of thruster 3";
  Thrusters.Fault verticalFault "Fault injection of thruster 4";
  Thrusters.Allocation allocation(r = data.r) "tau = B*F";
  Mechanics.AttachmentPoint attachment(r = data.attachment) "Where a tether pulls";
  Contact.Seabed seabed(length = data.length, beam = data.beam, height = data.height, depth = site.seabedDepth, slope = site.seabedSlope, slopeDirection = site.seabedSlopeDirection, stiffness = site.contactStiffness, damping = site.seabedDamping, rampDepth = site.contactRampDepth, friction = site.seabedFriction, slipVelocity = site.slipVelocity) "Seabed contact";
  Contact.VerticalCylinders platformLegs(n = 4, length = data.length, beam = data.beam, x = site.platformX*ones(4) + site.legX, y = site.platformY*ones(4) + site.legY, radius = site.legRadius, present = if site.platform then 1.0 else 0.0, stiffness = site.contactStiffness, damping = site.structureDamping, rampDepth = site.contactRampDepth, friction = site.structureFriction, slipVelocity = site.slipVelocity) "Contact with the oil platform's legs";
  Control.DepthHold depthControl(Kp = data.depthKp, Ki = data.depthKi, Kd = data.depthKd, Tf = data.pidTf, Ttrack = data.pidTtrack, umax = data.pidUmax, antiWindup = if data.pidAntiWindup then 1.0 else 0.0, zStart = eta1_start[3]) "Depth hold on thruster 4";
  Control.HeadingHold headingControl(Kp = data.headingKp, Ki = data.headingKi, Kd = data.headingKd, Tf = data.pidTf, Ttrack = data.pidTtrack, umax = data.pidUmax, antiWindup = if data.pidAntiWindup then 1.0 else 0.0, psiStart = eta2_start[3]) "Heading hold on thruster 3";
equation
  // sea current and relative velocity
  connect(seaCurrent.speed, currentSpeed);
  connect(seaCurrent.alpha, currentAlpha);
  connect(seaCurrent.beta, currentBeta);
  connect(seaCurrent.eta, kinematics.eta);
  connect(seaCurrent.nu, rigidBody.nu);
  connect(seaCurrent.R, kinematics.R);
  // hydrodynamic and hydrostatic loads
  connect(addedMassCoriolis.nu_r, seaCurrent.nu_r);
  connect(damping.nu_r, seaCurrent.nu_r);
  connect(restoring.eta, kinematics.eta);
  connect(restoring.R, kinematics.R);
  connect(rigidBody.tauAddedMassCoriolis, addedMassCoriolis.tau);
  connect(rigidBody.tauDamping, damping.tau);
  connect(rigidBody.tauRestoring, restoring.tau);
  // contact with the seabed and the platform's legs
  connect(seabed.eta, kinematics.eta);
  connect(seabed.nu, rigidBody.nu);
  connect(seabed.R, kinematics.R);
  connect(platformLegs.eta, kinematics.eta);
  connect(platformLegs.nu, rigidBody.nu);
  connect(platformLegs.R, kinematics.R);
  connect(attachment.eta, kinematics.eta);
  connect(attachment.nu, rigidBody.nu);
  connect(attachment.R, kinematics.R);
  connect(attachment.force, attachmentForce);
  rigidBody.tauExternal = seabed.tau + platformLegs.tau + attachment.tau + tauExternal;
  // controllers
  connect(depthControl.depthRef, depthRef);
  connect(depthControl.enable, depthHoldOn);
  connect(depthControl.voltageManual, voltageCommand[4]);
  depthControl.z = kinematics.eta[3] + depthBias;
  connect(headingControl.headingRef, headingRef);
  connect(headingControl.enable, headingHoldOn);
  connect(headingControl.voltageManual, voltageCommand[3]);
  headingControl.psi = kinematics.eta[6] + headingBias;
  // thrusters and allocation
  connect(backLeftFault.voltageCommand, voltageCommand[1]);
  connect(backRightFault.voltageCommand, voltageCommand[2]);
  connect(lateralFault.voltageCommand, headingControl.voltage);
  connect(verticalFault.voltageCommand, depthControl.voltage);
  {backLeftFault.stuck, backRightFault.stuck, lateralFault.stuck, verticalFault.stuck} = thrusterStuck;
  {backLeftFault.reversed, backRightFault.reversed, lateralFault.reversed, verticalFault.reversed} = thrusterReversed;
  connect(backLeftThruster.voltageCommand, backLeftFault.voltage);
  connect(backRightThruster.voltageCommand, backRightFault.voltage);
  connect(lateralThruster.voltageCommand, lateralFault.voltage);
  connect(verticalThruster.voltageCommand, verticalFault.voltage);
  allocation.F = {thrusterEfficiency[1]*backLeftThruster.F, thrusterEfficiency[2]*backRightThruster.F, thrusterEfficiency[3]*lateralThruster.F, thrusterEfficiency[4]*verticalThruster.F};
  connect(rigidBody.tau, allocation.tau);
  // kinematics
  connect(kinematics.nu, rigidBody.nu);
  // outputs
  eta = kinematics.eta;
  nu = rigidBody.nu;
  nuDot = rigidBody.nuDot;
  tau = allocation.tau;
  F = allocation.F;
  V = {backLeftThruster.voltage, backRightThruster.voltage, lateralThruster.voltage, verticalThruster.voltage};
  altitude = seabed.altitude;
  seabedForce = seabed.force;
  seabedContact = seabed.inContact;
  structureClearance = platformLegs.clearance;
  structureForce = platformLegs.force;
  structureContact = platformLegs.inContact;
  attachmentPosition = attachment.position;
  attachmentVelocity = attachment.velocity;
  seaCurrentNED = seaCurrent.velocity;
  annotation(Documentation(info="<html>
<p>The KAXAN ROV of thesis §2.5 (108 kg, 1.1 m &times; 0.65 m &times; 0.5 m, four Tecnadyne
thrusters), solving thesis eq. 2.18 with Fossen's skew-symmetric Coriolis matrices:</p>
<pre>  M nu_dot + C_RB(nu) nu + C_A(nu_r) nu_r + D(nu_r) nu_r + g(eta) = tau = B F
  eta_dot = J(eta) nu,   nu_r = nu - nu_c</pre>
<p>Signal flow: <code>voltageCommand</code> &rarr; (thrusters 3/4 through <code>headingControl</code>
/ <code>depthControl</code>, which pass the operator voltage through while their hold is off)
&rarr; <code>Tecnadyne520/540</code> &rarr; <code>allocation</code> (&tau; = B F) &rarr;
<code>rigidBody</code> (&nu;) &rarr; <code>kinematics</code> (&eta;). <code>seaCurrent</code> (the
uniform current of the inputs, the depth profile and variation of <code>sea</code>) forms
&nu;<sub>r</sub> for <code>addedMassCoriolis</code> and <code>damping</code>; <code>restoring</code>
uses &eta;.</p>
<p>All vehicle numbers come from the record <code>data</code> (<code>Data.Kaxan</code>).
Initial state: &eta; = (eta1_start, eta2_start), &nu; = 0, thrust lag states 0, PID integrals 0.</p>
</html>"));
end Kaxan;
