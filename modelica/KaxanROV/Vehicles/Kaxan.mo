within KaxanROV.Vehicles;
model Kaxan "CIDESI's KAXAN ROV: 6-DOF dynamics (thesis eq. 2.18), four Tecnadyne thrusters, sea current, depth and heading hold"
  // Rigid body and hydrostatics (thesis §2.3.1, §2.3.4, §2.5); defaults: UsersGuide.ParameterEstimation
  parameter Types.Mass m = 108 "Mass (thesis §2.5)";
  parameter Types.MomentOfInertia Ix = 6.05 "Moment of inertia about x";
  parameter Types.MomentOfInertia Iy = 13.14 "Moment of inertia about y";
  parameter Types.MomentOfInertia Iz = 14.69 "Moment of inertia about z";
  parameter Types.Position rG[3] = {0.0, 0.0, 0.0} "Centre of gravity {xG, yG, zG}";
  parameter Types.Position rB[3] = {0.0, 0.0, -0.05} "Centre of buoyancy {xB, yB, zB}";
  parameter Types.Acceleration_g g = 9.81 "Gravitational acceleration";
  parameter Types.Density rho = 1025 "Water density";
  parameter Types.Volume volume = m/rho "Displaced volume (default: neutrally buoyant)";
  // Added mass (thesis §2.3.1, §2.3.5)
  parameter Types.AddedMass X_udot = -72.8 "Added mass in surge";
  parameter Types.AddedMass Y_vdot = -72.8 "Added mass in sway";
  parameter Types.AddedMass Z_wdot = -79.6 "Added mass in heave";
  parameter Types.AddedMomentOfInertia K_pdot = -4.3 "Added inertia in roll";
  parameter Types.AddedMomentOfInertia M_qdot = -9.5 "Added inertia in pitch";
  parameter Types.AddedMomentOfInertia N_rdot = -9.9 "Added inertia in yaw";
  // Damping (thesis §2.3.3, §2.3.5)
  parameter Types.TranslationalDampingConstant X_u = -16.7 "Linear surge damping";
  parameter Types.TranslationalDampingConstant Y_v = -28.2 "Linear sway damping";
  parameter Types.TranslationalDampingConstant Z_w = -86.1 "Linear heave damping";
  parameter Types.RotationalDampingConstant K_p = -0.43 "Linear roll damping";
  parameter Types.RotationalDampingConstant M_q = -1.6 "Linear pitch damping";
  parameter Types.RotationalDampingConstant N_r = -1.3 "Linear yaw damping";
  parameter Types.QuadraticTranslationalDamping X_uu = -166.6 "Quadratic surge damping";
  parameter Types.QuadraticTranslationalDamping Y_vv = -281.9 "Quadratic sway damping";
  parameter Types.QuadraticTranslationalDamping Z_ww = -10.0 "Quadratic heave damping";
  parameter Types.QuadraticRotationalDamping K_pp = -4.25 "Quadratic roll damping";
  parameter Types.QuadraticRotationalDamping M_qq = -15.9 "Quadratic pitch damping";
  parameter Types.QuadraticRotationalDamping N_rr = -13.2 "Quadratic yaw damping";
  // Thrusters (thesis §2.3.6, §3.5)
  parameter Types.Position r[4,3] = {{-0.45, -0.175, -0.1}, {-0.45, 0.215, -0.1}, {0.135, 0.0, 0.07}, {-0.022, 0.02, 0.0}} "Thruster positions r_i (row i = thruster i)";
  parameter Types.Time thrusterT = 0 "Thruster time constant (0 = static)";
  // Controllers (thesis ch. 4-5, UsersGuide.ThesisCorrections)
  parameter Real depthKp = 65 "Depth PID proportional gain, V/m";
  parameter Real depthKi = 0 "Depth PID integral gain, V/(m.s)";
  parameter Real depthKd = 30 "Depth PID derivative gain, V.s/m";
  parameter Real headingKp = 250 "Heading PID proportional gain, V/rad";
  parameter Real headingKi = 300 "Heading PID integral gain, V/(rad.s)";
  parameter Real headingKd = 50 "Heading PID derivative gain, V.s/rad";
  parameter Types.Time pidTf = 0.05 "Derivative filter time constant of both PIDs";
  parameter Types.Time pidTtrack = 0.5 "Bumpless-transfer tracking time constant of both PIDs";
  parameter Types.Voltage pidUmax = 5 "Output limit of both PIDs";
  parameter Real pidAntiWindup(min = 0, max = 1) = 1 "1 = conditional-integration anti-windup in both PIDs, 0 = plain integral (thesis)";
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
  Interfaces.RealOutput eta[6] "Position and attitude {x, y, z, phi, theta, psi} (NED)";
  Interfaces.RealOutput nu[6] "Body velocity {u, v, w, p, q, r}";
  Interfaces.RealOutput nuDot[6] "Body acceleration der(nu)";
  Interfaces.RealOutput tau[6] "Thruster forces and moments {X, Y, Z, K, M, N}";
  Interfaces.RealOutput F[4] "Thrusts F1..F4, N";
  Interfaces.RealOutput V[4] "Applied control voltages of thrusters 1..4, V";

  Mechanics.Kinematics kinematics(eta1_start = eta1_start, eta2_start = eta2_start) "der(eta) = J(eta)*nu";
  Mechanics.RigidBody rigidBody(m = m, Ix = Ix, Iy = Iy, Iz = Iz, rG = rG, X_udot = X_udot, Y_vdot = Y_vdot, Z_wdot = Z_wdot, K_pdot = K_pdot, M_qdot = M_qdot, N_rdot = N_rdot) "M*der(nu) + C_RB(nu)*nu = loads";
  Hydrodynamics.AddedMassCoriolis addedMassCoriolis(X_udot = X_udot, Y_vdot = Y_vdot, Z_wdot = Z_wdot, K_pdot = K_pdot, M_qdot = M_qdot, N_rdot = N_rdot) "-C_A(nu_r)*nu_r";
  Hydrodynamics.Damping damping(X_u = X_u, Y_v = Y_v, Z_w = Z_w, K_p = K_p, M_q = M_q, N_r = N_r, X_uu = X_uu, Y_vv = Y_vv, Z_ww = Z_ww, K_pp = K_pp, M_qq = M_qq, N_rr = N_rr) "-D(nu_r)*nu_r";
  Hydrodynamics.Restoring restoring(m = m, g = g, rho = rho, volume = volume, rG = rG, rB = rB) "-g(eta)";
  Environment.SeaCurrent seaCurrent "nu_c and nu_r = nu - nu_c";
  Thrusters.Tecnadyne520 backLeftThruster(T = thrusterT) "Thruster 1, back left";
  Thrusters.Tecnadyne520 backRightThruster(T = thrusterT) "Thruster 2, back right";
  Thrusters.Tecnadyne540 lateralThruster(T = thrusterT) "Thruster 3, lateral";
  Thrusters.Tecnadyne540 verticalThruster(T = thrusterT) "Thruster 4, vertical";
  Thrusters.Allocation allocation(r = r) "tau = B*F";
  Control.DepthHold depthControl(Kp = depthKp, Ki = depthKi, Kd = depthKd, Tf = pidTf, Ttrack = pidTtrack, umax = pidUmax, antiWindup = pidAntiWindup, zStart = eta1_start[3]) "Depth hold on thruster 4";
  Control.HeadingHold headingControl(Kp = headingKp, Ki = headingKi, Kd = headingKd, Tf = pidTf, Ttrack = pidTtrack, umax = pidUmax, antiWindup = pidAntiWindup, psiStart = eta2_start[3]) "Heading hold on thruster 3";
equation
  // sea current and relative velocity
  connect(seaCurrent.speed, currentSpeed);
  connect(seaCurrent.alpha, currentAlpha);
  connect(seaCurrent.beta, currentBeta);
  connect(seaCurrent.eta, kinematics.eta);
  connect(seaCurrent.nu, rigidBody.nu);
  // hydrodynamic and hydrostatic loads
  connect(addedMassCoriolis.nu_r, seaCurrent.nu_r);
  connect(damping.nu_r, seaCurrent.nu_r);
  connect(restoring.eta, kinematics.eta);
  connect(rigidBody.tauAddedMassCoriolis, addedMassCoriolis.tau);
  connect(rigidBody.tauDamping, damping.tau);
  connect(rigidBody.tauRestoring, restoring.tau);
  // controllers
  connect(depthControl.depthRef, depthRef);
  connect(depthControl.enable, depthHoldOn);
  connect(depthControl.voltageManual, voltageCommand[4]);
  depthControl.z = kinematics.eta[3];
  connect(headingControl.headingRef, headingRef);
  connect(headingControl.enable, headingHoldOn);
  connect(headingControl.voltageManual, voltageCommand[3]);
  headingControl.psi = kinematics.eta[6];
  // thrusters and allocation
  connect(backLeftThruster.voltageCommand, voltageCommand[1]);
  connect(backRightThruster.voltageCommand, voltageCommand[2]);
  connect(lateralThruster.voltageCommand, headingControl.voltage);
  connect(verticalThruster.voltageCommand, depthControl.voltage);
  allocation.F = {backLeftThruster.F, backRightThruster.F, lateralThruster.F, verticalThruster.F};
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
  annotation(Documentation(info="<html>
<p>The KAXAN ROV of thesis §2.5 (108 kg, 1.1 m &times; 0.65 m &times; 0.5 m, four Tecnadyne
thrusters), solving thesis eq. 2.18 with Fossen's skew-symmetric Coriolis matrices:</p>
<pre>  M nu_dot + C_RB(nu) nu + C_A(nu_r) nu_r + D(nu_r) nu_r + g(eta) = tau = B F
  eta_dot = J(eta) nu,   nu_r = nu - nu_c</pre>
<p>Signal flow: <code>voltageCommand</code> &rarr; (thrusters 3/4 through <code>headingControl</code>
/ <code>depthControl</code>, which pass the operator voltage through while their hold is off)
&rarr; <code>Tecnadyne520/540</code> &rarr; <code>allocation</code> (&tau; = B F) &rarr;
<code>rigidBody</code> (&nu;) &rarr; <code>kinematics</code> (&eta;). <code>seaCurrent</code> forms
&nu;<sub>r</sub> for <code>addedMassCoriolis</code> and <code>damping</code>; <code>restoring</code>
uses &eta;.</p>
<p>Initial state: &eta; = (eta1_start, eta2_start), &nu; = 0, thrust lag states 0, PID integrals 0.</p>
</html>"));
end Kaxan;
