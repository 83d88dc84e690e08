within KaxanROV.Export;
model KaxanROV "KAXAN ROV for FMI export: operator voltages, holds and sea current in; eta, nu, nu_dot, tau, thrusts, voltages out"
  // parameters (names, units and ranges are the FMU interface, fmus/KaxanROV.md; defaults: Data.Kaxan)
  parameter Types.Mass m(min = 1e-3, max = 1e4) = Data.kaxan.m "Mass of the vehicle (thesis §2.5)";
  parameter Types.MomentOfInertia Ix(min = 1e-6, max = 1e4) = Data.kaxan.Ix "Moment of inertia about the body x axis (solid box estimate)";
  parameter Types.MomentOfInertia Iy(min = 1e-6, max = 1e4) = Data.kaxan.Iy "Moment of inertia about the body y axis (solid box estimate)";
  parameter Types.MomentOfInertia Iz(min = 1e-6, max = 1e4) = Data.kaxan.Iz "Moment of inertia about the body z axis (solid box estimate)";
  parameter Types.Position xG(min = -1, max = 1) = Data.kaxan.rG[1] "Centre of gravity, body x coordinate";
  parameter Types.Position yG(min = -1, max = 1) = Data.kaxan.rG[2] "Centre of gravity, body y coordinate";
  parameter Types.Position zG(min = -1, max = 1) = Data.kaxan.rG[3] "Centre of gravity, body z coordinate";
  parameter Types.Position xB(min = -1, max = 1) = Data.kaxan.rB[1] "Centre of buoyancy, body x coordinate (z_B < 0: above the CG)";
  parameter Types.Position yB(min = -1, max = 1) = Data.kaxan.rB[2] "Centre of buoyancy, body y coordinate (z_B < 0: above the CG)";
  parameter Types.Position zB(min = -1, max = 1) = Data.kaxan.rB[3] "Centre of buoyancy, body z coordinate (z_B < 0: above the CG)";
  parameter Types.Density rho(min = 900, max = 1100) = Data.kaxan.rho "Density of the water";
  parameter Types.Volume volume(min = 1e-6, max = 10) = Data.kaxan.volume "Displaced volume (default m/rho: neutrally buoyant)";
  parameter Types.Acceleration_g g(min = 9, max = 10) = Data.kaxan.g "Gravitational acceleration";
  parameter Types.AddedMass X_udot(min = -1e4, max = 0) = Data.kaxan.X_udot "Added-mass derivative in surge (SNAME sign, <= 0)";
  parameter Types.AddedMass Y_vdot(min = -1e4, max = 0) = Data.kaxan.Y_vdot "Added-mass derivative in sway (SNAME sign, <= 0)";
  parameter Types.AddedMass Z_wdot(min = -1e4, max = 0) = Data.kaxan.Z_wdot "Added-mass derivative in heave (SNAME sign, <= 0)";
  parameter Types.AddedMomentOfInertia K_pdot(min = -1e4, max = 0) = Data.kaxan.K_pdot "Added-mass derivative in roll (SNAME sign, <= 0)";
  parameter Types.AddedMomentOfInertia M_qdot(min = -1e4, max = 0) = Data.kaxan.M_qdot "Added-mass derivative in pitch (SNAME sign, <= 0)";
  parameter Types.AddedMomentOfInertia N_rdot(min = -1e4, max = 0) = Data.kaxan.N_rdot "Added-mass derivative in yaw (SNAME sign, <= 0)";
  parameter Types.TranslationalDampingConstant X_u(min = -1e4, max = 0) = Data.kaxan.X_u "Linear damping derivative in surge (SNAME sign, <= 0)";
  parameter Types.TranslationalDampingConstant Y_v(min = -1e4, max = 0) = Data.kaxan.Y_v "Linear damping derivative in sway (SNAME sign, <= 0)";
  parameter Types.TranslationalDampingConstant Z_w(min = -1e4, max = 0) = Data.kaxan.Z_w "Linear damping derivative in heave (SNAME sign, <= 0)";
  parameter Types.RotationalDampingConstant K_p(min = -1e4, max = 0) = Data.kaxan.K_p "Linear damping derivative in roll (SNAME sign, <= 0)";
  parameter Types.RotationalDampingConstant M_q(min = -1e4, max = 0) = Data.kaxan.M_q "Linear damping derivative in pitch (SNAME sign, <= 0)";
  parameter Types.RotationalDampingConstant N_r(min = -1e4, max = 0) = Data.kaxan.N_r "Linear damping derivative in yaw (SNAME sign, <= 0)";
  parameter Types.QuadraticTranslationalDamping X_uu(min = -1e4, max = 0) = Data.kaxan.X_uu "Quadratic damping derivative in surge (SNAME sign, <= 0)";
  parameter Types.QuadraticTranslationalDamping Y_vv(min = -1e4, max = 0) = Data.kaxan.Y_vv "Quadratic damping derivative in sway (SNAME sign, <= 0)";
  parameter Types.QuadraticTranslationalDamping Z_ww(min = -1e4, max = 0) = Data.kaxan.Z_ww "Quadratic damping derivative in heave (SNAME sign, <= 0)";
  parameter Types.QuadraticRotationalDamping K_pp(min = -1e4, max = 0) = Data.kaxan.K_pp "Quadratic damping derivative in roll (SNAME sign, <= 0)";
  parameter Types.QuadraticRotationalDamping M_qq(min = -1e4, max = 0) = Data.kaxan.M_qq "Quadratic damping derivative in pitch (SNAME sign, <= 0)";
  parameter Types.QuadraticRotationalDamping N_rr(min = -1e4, max = 0) = Data.kaxan.N_rr "Quadratic damping derivative in yaw (SNAME sign, <= 0)";
  parameter Types.DepthProportionalGain depth_Kp(min = 0, max = 1e4) = Data.kaxan.depthKp "Depth PID proportional gain (thesis 'new', table 4.4)";
  parameter Types.DepthIntegralGain depth_Ki(min = 0, max = 1e4) = Data.kaxan.depthKi "Depth PID integral gain";
  parameter Types.DepthDerivativeGain depth_Kd(min = 0, max = 1e4) = Data.kaxan.depthKd "Depth PID derivative gain";
  parameter Types.HeadingProportionalGain heading_Kp(min = 0, max = 1e5) = Data.kaxan.headingKp "Heading PID proportional gain (thesis §5.1)";
  parameter Types.HeadingIntegralGain heading_Ki(min = 0, max = 1e5) = Data.kaxan.headingKi "Heading PID integral gain (thesis §5.2)";
  parameter Types.HeadingDerivativeGain heading_Kd(min = 0, max = 1e5) = Data.kaxan.headingKd "Heading PID derivative gain (thesis §5.3)";
  parameter Types.Time pid_Tf(min = 1e-4, max = 10) = Data.kaxan.pidTf "Derivative filter time constant of both PIDs";
  parameter Types.Time pid_Ttrack(min = 1e-3, max = 100) = Data.kaxan.pidTtrack "Bumpless-transfer tracking time constant of both PIDs";
  parameter Types.Voltage pid_umax(min = 0, max = 5) = Data.kaxan.pidUmax "Output limit of both PIDs (thruster input range)";
  parameter Boolean pid_antiwindup = Data.kaxan.pidAntiWindup "= true, if both PIDs stop integrating while saturated (conditional integration); false = the thesis' plain integral";
  parameter Types.Time thruster_T(min = 0, max = 10) = Data.kaxan.thrusterT "First-order thruster time constant (0 = static thrusters)";
  parameter Types.Position r1x(min = -1, max = 1) = Data.kaxan.r[1,1] "Position of thruster 1 (back left), body x coordinate";
  parameter Types.Position r1y(min = -1, max = 1) = Data.kaxan.r[1,2] "Position of thruster 1 (back left), body y coordinate";
  parameter Types.Position r1z(min = -1, max = 1) = Data.kaxan.r[1,3] "Position of thruster 1 (back left), body z coordinate";
  parameter Types.Position r2x(min = -1, max = 1) = Data.kaxan.r[2,1] "Position of thruster 2 (back right), body x coordinate";
  parameter Types.Position r2y(min = -1, max = 1) = Data.kaxan.r[2,2] "Position of thruster 2 (back right), body y coordinate";
  parameter Types.Position r2z(min = -1, max = 1) = Data.kaxan.r[2,3] "Position of thruster 2 (back right), body z coordinate";
  parameter Types.Position r3x(min = -1, max = 1) = Data.kaxan.r[3,1] "Position of thruster 3 (lateral), body x coordinate";
  parameter Types.Position r3y(min = -1, max = 1) = Data.kaxan.r[3,2] "Position of thruster 3 (lateral), body y coordinate";
  parameter Types.Position r3z(min = -1, max = 1) = Data.kaxan.r[3,3] "Position of thruster 3 (lateral), body z coordinate";
  parameter Types.Position r4x(min = -1, max = 1) = Data.kaxan.r[4,1] "Position of thruster 4 (vertical), body x coordinate";
  parameter Types.Position r4y(min = -1, max = 1) = Data.kaxan.r[4,2] "Position of thruster 4 (vertical), body y coordinate";
  parameter Types.Position r4z(min = -1, max = 1) = Data.kaxan.r[4,3] "Position of thruster 4 (vertical), body z coordinate";
  parameter Types.Position seabed_depth(min = 0.5, max = 1e4) = Data.site.seabedDepth "Depth of the seabed below the NED origin";
  parameter Types.Angle seabed_slope(min = -0.5, max = 0.5) = Data.site.seabedSlope "Inclination of the seabed (0 = level)";
  parameter Types.Angle seabed_slope_direction(min = -7, max = 7) = Data.site.seabedSlopeDirection "Heading of the seabed's downhill direction";
  parameter Boolean platform = Data.site.platform "= true, if the oil platform's four legs stand in the water";
  parameter Types.Position platform_x(min = -1e4, max = 1e4) = Data.site.platformX "North position of the platform's centre";
  parameter Types.Position platform_y(min = -1e4, max = 1e4) = Data.site.platformY "East position of the platform's centre";
  parameter Types.Position leg_x[4](each min = -100, each max = 100) = Data.site.legX "North offsets of the platform's legs from its centre";
  parameter Types.Position leg_y[4](each min = -100, each max = 100) = Data.site.legY "East offsets of the platform's legs from its centre";
  parameter Types.Length leg_radius[4](each min = 0, each max = 20) = Data.site.legRadius "Radii of the platform's legs";
  parameter Types.TranslationalSpringConstant contact_stiffness(min = 1e2, max = 1e6) = Data.site.contactStiffness "Normal contact stiffness per contact point";
  parameter Types.TranslationalDampingConstant seabed_damping(min = 0, max = 1e5) = Data.site.seabedDamping "Normal contact damping per corner on the seabed";
  parameter Types.TranslationalDampingConstant structure_damping(min = 0, max = 1e5) = Data.site.structureDamping "Normal contact damping of a platform-leg contact";
  parameter Real seabed_friction(min = 0, max = 2) = Data.site.seabedFriction "Coulomb friction coefficient on the seabed";
  parameter Real structure_friction(min = 0, max = 2) = Data.site.structureFriction "Coulomb friction coefficient on the platform's legs";
  parameter Types.Position x_start(min = -1e4, max = 1e4) = 0 "Initial NED x position";
  parameter Types.Position y_start(min = -1e4, max = 1e4) = 0 "Initial NED y position";
  parameter Types.Position z_start(min = -1e4, max = 1e4) = 0 "Initial NED z position (depth, positive down)";
  parameter Types.Angle phi_start(min = -3.1416, max = 3.1416) = 0 "Initial roll angle";
  parameter Types.Angle theta_start(min = -1.5, max = 1.5) = 0 "Initial pitch angle";
  parameter Types.Angle psi_start(min = -100, max = 100) = 0 "Initial heading angle";
  // inputs
  input Types.Voltage V1_cmd(start = 0) "Operator control voltage for thruster 1 (back left)";
  input Types.Voltage V2_cmd(start = 0) "Operator control voltage for thruster 2 (back right)";
  input Types.Voltage V3_cmd(start = 0) "Operator control voltage for thruster 3 (lateral)";
  input Types.Voltage V4_cmd(start = 0) "Operator control voltage for thruster 4 (vertical)";
  input Types.Position depth_ref(start = 0) "Desired depth (NED z, positive down)";
  input Types.Angle heading_ref(start = 0) "Desired heading psi_d";
  input Boolean depth_hold(start = false) "= true, if the depth PID drives thruster 4 instead of V4_cmd";
  input Boolean heading_hold(start = false) "= true, if the heading PID drives thruster 3 instead of V3_cmd";
  input Types.Velocity current_speed(start = 0) "Sea-current speed V_c";
  input Types.Angle current_alpha(start = 0) "Sea-current angle of attack alpha_c";
  input Types.Angle current_beta(start = 0) "Sea-current sideslip angle beta_c";
  input Real thruster1_efficiency(start = 1, min = 0, max = 1) "Fault: fraction of its thrust thruster 1 delivers (1 = healthy, 0 = dead)";
  input Real thruster2_efficiency(start = 1, min = 0, max = 1) "Fault: fraction of its thrust thruster 2 delivers (1 = healthy, 0 = dead)";
  input Real thruster3_efficiency(start = 1, min = 0, max = 1) "Fault: fraction of its thrust thruster 3 delivers (1 = healthy, 0 = dead)";
  input Real thruster4_efficiency(start = 1, min = 0, max = 1) "Fault: fraction of its thrust thruster 4 delivers (1 = healthy, 0 = dead)";
  input Boolean thruster1_stuck(start = false) "Fault: = true, if thruster 1 keeps the command it had";
  input Boolean thruster2_stuck(start = false) "Fault: = true, if thruster 2 keeps the command it had";
  input Boolean thruster3_stuck(start = false) "Fault: = true, if thruster 3 keeps the command it had";
  input Boolean thruster4_stuck(start = false) "Fault: = true, if thruster 4 keeps the command it had";
  input Boolean thruster1_reversed(start = false) "Fault: = true, if thruster 1 receives its command with the opposite sign";
  input Boolean thruster2_reversed(start = false) "Fault: = true, if thruster 2 receives its command with the opposite sign";
  input Boolean thruster3_reversed(start = false) "Fault: = true, if thruster 3 receives its command with the opposite sign";
  input Boolean thruster4_reversed(start = false) "Fault: = true, if thruster 4 receives its command with the opposite sign";
  input Types.Position depth_bias(start = 0) "Fault: bias of the depth sensor seen by the depth PID (not by the plant)";
  input Types.Angle heading_bias(start = 0) "Fault: bias of the heading sensor seen by the heading PID (not by the plant)";
  // outputs
  output Types.Position x "North position (eta)";
  output Types.Position y "East position (eta)";
  output Types.Position z "Depth, positive down (eta)";
  output Types.Angle phi "Roll angle (eta)";
  output Types.Angle theta "Pitch angle (eta)";
  output Types.Angle psi "Heading, not wrapped (eta)";
  output Types.Velocity u "Surge velocity (nu)";
  output Types.Velocity v "Sway velocity (nu)";
  output Types.Velocity w "Heave velocity (nu)";
  output Types.AngularVelocity p "Roll rate (nu)";
  output Types.AngularVelocity q "Pitch rate (nu)";
  output Types.AngularVelocity r "Yaw rate (nu)";
  output Types.Acceleration u_dot "Surge acceleration (nu_dot)";
  output Types.Acceleration v_dot "Sway acceleration (nu_dot)";
  output Types.Acceleration w_dot "Heave acceleration (nu_dot)";
  output Types.AngularAcceleration p_dot "Roll acceleration (nu_dot)";
  output Types.AngularAcceleration q_dot "Pitch acceleration (nu_dot)";
  output Types.AngularAcceleration r_dot "Yaw acceleration (nu_dot)";
  output Types.Force tau_X "Thruster surge force X (tau = B F)";
  output Types.Force tau_Y "Thruster sway force Y";
  output Types.Force tau_Z "Thruster heave force Z";
  output Types.Torque tau_K "Thruster roll moment K";
  output Types.Torque tau_M "Thruster pitch moment M";
  output Types.Torque tau_N "Thruster yaw moment N";
  output Types.Force F1 "Thrust of thruster 1 (back left)";
  output Types.Force F2 "Thrust of thruster 2 (back right)";
  output Types.Force F3 "Thrust of thruster 3 (lateral)";
  output Types.Force F4 "Thrust of thruster 4 (vertical)";
  output Types.Voltage V1 "Applied control voltage of thruster 1 (after control and saturation)";
  output Types.Voltage V2 "Applied control voltage of thruster 2 (after control and saturation)";
  output Types.Voltage V3 "Applied control voltage of thruster 3 (after control and saturation)";
  output Types.Voltage V4 "Applied control voltage of thruster 4 (after control and saturation)";
  output Types.Position altitude "Height of the vehicle's lowest corner above the seabed (< 0: pressed into it)";
  output Types.Force seabed_force "Normal force of the seabed on the vehicle";
  output Real seabed_contact "1 while the vehicle touches the seabed, else 0";
  output Types.Position structure_clearance "Distance from the vehicle to the nearest platform leg (1e6 without the platform)";
  output Types.Force structure_force "Normal force of the platform's legs on the vehicle";
  output Real structure_contact "1 while the vehicle touches a platform leg, else 0";

  Vehicles.Kaxan vehicle(data(m = m, Ix = Ix, Iy = Iy, Iz = Iz, rG = {xG, yG, zG}, rB = {xB, yB, zB}, g = g, rho = rho, volume = volume, X_udot = X_udot, Y_vdot = Y_vdot, Z_wdot = Z_wdot, K_pdot = K_pdot, M_qdot = M_qdot, N_rdot = N_rdot, X_u = X_u, Y_v = Y_v, Z_w = Z_w, K_p = K_p, M_q = M_q, N_r = N_r, X_uu = X_uu, Y_vv = Y_vv, Z_ww = Z_ww, K_pp = K_pp, M_qq = M_qq, N_rr = N_rr, r = {{r1x, r1y, r1z}, {r2x, r2y, r2z}, {r3x, r3y, r3z}, {r4x, r4y, r4z}}, thrusterT = thruster_T, depthKp = depth_Kp, depthKi = depth_Ki, depthKd = depth_Kd, headingKp = heading_Kp, headingKi = heading_Ki, headingKd = heading_Kd, pidTf = pid_Tf, pidTtrack = pid_Ttrack, pidUmax = pid_umax, pidAntiWindup = pid_antiwindup), site(seabedDepth = seabed_depth, seabedSlope = seabed_slope, seabedSlopeDirection = seabed_slope_direction, platform = platform, platformX = platform_x, platformY = platform_y, legX = leg_x, legY = leg_y, legRadius = leg_radius, contactStiffness = contact_stiffness, seabedDamping = seabed_damping, structureDamping = structure_damping, seabedFriction = seabed_friction, structureFriction = structure_friction), eta1_start = {x_start, y_start, z_start}, eta2_start = {phi_start, theta_start, psi_start}) "The KAXAN vehicle model";
equation
  vehicle.voltageCommand = {V1_cmd, V2_cmd, V3_cmd, V4_cmd};
  vehicle.depthRef = depth_ref;
  vehicle.headingRef = heading_ref;
  vehicle.depthHoldOn = if depth_hold then 1.0 else 0.0;
  vehicle.headingHoldOn = if heading_hold then 1.0 else 0.0;
  vehicle.currentSpeed = current_speed;
  vehicle.currentAlpha = current_alpha;
  vehicle.currentBeta = current_beta;
  vehicle.thrusterEfficiency = {thruster1_efficiency, thruster2_efficiency, thruster3_efficiency, thruster4_efficiency};
  vehicle.thrusterStuck = {if thruster1_stuck then 1.0 else 0.0, if thruster2_stuck then 1.0 else 0.0, if thruster3_stuck then 1.0 else 0.0, if thruster4_stuck then 1.0 else 0.0};
  vehicle.thrusterReversed = {if thruster1_reversed then 1.0 else 0.0, if thruster2_reversed then 1.0 else 0.0, if thruster3_reversed then 1.0 else 0.0, if thruster4_reversed then 1.0 else 0.0};
  vehicle.depthBias = depth_bias;
  vehicle.headingBias = heading_bias;
  {x, y, z, phi, theta, psi} = vehicle.eta;
  {u, v, w, p, q, r} = vehicle.nu;
  {u_dot, v_dot, w_dot, p_dot, q_dot, r_dot} = vehicle.nuDot;
  {tau_X, tau_Y, tau_Z, tau_K, tau_M, tau_N} = vehicle.tau;
  {F1, F2, F3, F4} = vehicle.F;
  {V1, V2, V3, V4} = vehicle.V;
  altitude = vehicle.altitude;
  seabed_force = vehicle.seabedForce;
  seabed_contact = vehicle.seabedContact;
  structure_clearance = vehicle.structureClearance;
  structure_force = vehicle.structureForce;
  structure_contact = vehicle.structureContact;
  annotation(experiment(StopTime = 25, Interval = 0.01, Tolerance = 1e-6),
    Documentation(info="<html>
<p>Signal-only top level of <code>Vehicles.Kaxan</code> (thesis eq. 2.18) with the exact FMI
variable names of fmus/KaxanROV.md: inputs <code>V1_cmd..V4_cmd</code>, <code>depth_ref</code>,
<code>heading_ref</code>, <code>depth_hold</code>, <code>heading_hold</code>,
<code>current_speed/alpha/beta</code>; outputs &eta; = (x, y, z, &phi;, &theta;, &psi;), &nu;,
&nu;&#775;, &tau;, F1..F4 and the applied voltages V1..V4. Every parameter has a physical
min/max (hydrodynamic derivatives &le; 0). The experiment annotation (25 s, the thesis' test
length, 10 ms output interval = the thesis' 100 Hz test mode, tolerance 1e-6) becomes the FMU's
DefaultExperiment. The interface, equations and parameter sources are tabulated in
<code>fmus/KaxanROV.md</code>.</p>
<p>The Boolean holds are turned into the Real enable signals of the controllers here (rumoca
0.10.2 accepts a Boolean input only in a continuous expression).</p>
</html>"));
end KaxanROV;
