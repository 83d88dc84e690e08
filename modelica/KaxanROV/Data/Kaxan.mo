within KaxanROV.Data;
record Kaxan "CIDESI's KAXAN ROV: mass, inertia, hydrodynamic derivatives, thruster positions, controller gains"
  // Rigid body and hydrostatics (thesis §2.3.1, §2.3.4, §2.5)
  parameter Types.Mass m = 108 "Mass (thesis §2.5)";
  parameter Types.MomentOfInertia Ix = 6.05 "Moment of inertia about x (solid box m(B^2+H^2)/12, ParameterEstimation §2)";
  parameter Types.MomentOfInertia Iy = 13.14 "Moment of inertia about y (solid box m(L^2+H^2)/12, ParameterEstimation §2)";
  parameter Types.MomentOfInertia Iz = 3.391 "Moment of inertia about z (calibrated to thesis tables 5.1-5.3 with N_rdot, kaxan calibrate, Calibration; solid box: 14.69)";
  parameter Types.Position rG[3] = {0.0, 0.0, 0.0} "Centre of gravity {xG, yG, zG} (body origin at the CG, thesis §2.3.5)";
  parameter Types.Position rB[3] = {0.0, 0.0, -0.1} "Centre of buoyancy {xB, yB, zB} (BG = 10 cm above the CG, estimate: the thesis calls the KAXAN very stable; not identified by its tables, Calibration)";
  parameter Types.Length length = 1.1 "Length of the bounding box, body x (thesis §2.5)";
  parameter Types.Length beam = 0.65 "Beam of the bounding box, body y (thesis §2.5)";
  parameter Types.Length height = 0.5 "Height of the bounding box, body z (thesis §2.5; centred on the CG, estimate)";
  parameter Types.Acceleration_g g = 9.81 "Gravitational acceleration";
  parameter Types.Density rho = 1025 "Density of sea water";
  parameter Types.Volume volume = m/rho "Displaced volume (neutrally buoyant, thesis §2.3.4)";
  // Added mass (thesis §2.3.1, §2.3.5)
  parameter Types.AddedMass X_udot = -72.8 "Added mass in surge (ellipsoid mean of surge and sway, ParameterEstimation §3)";
  parameter Types.AddedMass Y_vdot = -72.8 "Added mass in sway (ellipsoid mean of surge and sway, ParameterEstimation §3)";
  parameter Types.AddedMass Z_wdot = -83.58 "Added mass in heave (calibrated to thesis tables 4.1-4.4, kaxan calibrate, Calibration)";
  parameter Types.AddedMomentOfInertia K_pdot = -4.3 "Added inertia in roll (strip theory, ParameterEstimation §3)";
  parameter Types.AddedMomentOfInertia M_qdot = -9.5 "Added inertia in pitch (strip theory, ParameterEstimation §3)";
  parameter Types.AddedMomentOfInertia N_rdot = -2.0 "Added inertia in yaw (potential-flow ellipsoid, the lower bound of ParameterEstimation §3; only I_z - N_rdot is identified by tables 5.1-5.3, Calibration)";
  // Damping (thesis §2.3.3, §2.3.5)
  parameter Types.TranslationalDampingConstant X_u = -16.7 "Linear surge damping (0.1 x quadratic, ParameterEstimation §4)";
  parameter Types.TranslationalDampingConstant Y_v = -28.2 "Linear sway damping (0.1 x quadratic, ParameterEstimation §4)";
  parameter Types.TranslationalDampingConstant Z_w = -85.65 "Linear heave damping (calibrated to thesis tables 4.1-4.4, kaxan calibrate, Calibration)";
  parameter Types.RotationalDampingConstant K_p = -66.23 "Linear roll damping (critical damping of roll, damping ratio 1: no ringing, thesis tables 5.2-5.3 and §2.2, kaxan calibrate, Calibration)";
  parameter Types.RotationalDampingConstant M_q = -97.95 "Linear pitch damping (critical damping of pitch, damping ratio 1: no ringing, thesis tables 5.2-5.3 and §2.2, kaxan calibrate, Calibration)";
  parameter Types.RotationalDampingConstant N_r = -28.75 "Linear yaw damping (calibrated to thesis tables 5.1-5.3, kaxan calibrate, Calibration)";
  parameter Types.QuadraticTranslationalDamping X_uu = -166.6 "Quadratic surge damping (-rho/2 C_D B H, C_D = 1, ParameterEstimation §4)";
  parameter Types.QuadraticTranslationalDamping Y_vv = -281.9 "Quadratic sway damping (-rho/2 C_D L H, C_D = 1, ParameterEstimation §4)";
  parameter Types.QuadraticTranslationalDamping Z_ww = -10.0 "Quadratic heave damping (calibrated to thesis tables 4.1-4.4, kaxan calibrate, at its bound -10, Calibration)";
  parameter Types.QuadraticRotationalDamping K_pp = -4.25 "Quadratic roll damping (face strip drag, ParameterEstimation §4)";
  parameter Types.QuadraticRotationalDamping M_qq = -15.9 "Quadratic pitch damping (face strip drag, ParameterEstimation §4)";
  parameter Types.QuadraticRotationalDamping N_rr = -13.2 "Quadratic yaw damping (face strip drag, ParameterEstimation §4)";
  // Thrusters (thesis §2.3.6, §3.5, §3.6.3)
  parameter Types.Position r[4,3] = {{-0.45, -0.175, -0.1}, {-0.45, 0.215, -0.1}, {0.135, 0.0, 0.07}, {-0.022, 0.02, 0.0}} "Thruster positions r_i, row i = thruster i (reproduce the thesis' matrix_f_2_tau, §3.6.3)";
  parameter Types.Position attachment[3] = {-0.3, 0.0, -0.25} "Where an umbilical is attached, body frame (top of the frame, aft of the CG; estimate)";
  parameter Types.Time thrusterT = 0 "Thruster time constant (0 = static thrusters, as the thesis)";
  parameter Types.Voltage deadBand[4] = {0.75, 0.75, 0.0, 0.0} "Dead bands of thrusters 1..4, V (1, 2: the datasheet 0.75 V, thesis §3.5; 3, 4: 0 = the curve shifted to start at 0 V, as thesis tables 5.1 and 4.2 require, Calibration)";
  // Controllers (thesis ch. 4-5, UsersGuide.ThesisCorrections)
  parameter Types.DepthProportionalGain depthKp = 65 "Depth PID proportional gain (thesis 'new', §4.4)";
  parameter Types.DepthIntegralGain depthKi = 0 "Depth PID integral gain (thesis 'new', §4.4)";
  parameter Types.DepthDerivativeGain depthKd = 30 "Depth PID derivative gain (thesis 'new', §4.4)";
  parameter Types.HeadingProportionalGain headingKp = 250 "Heading PID proportional gain (thesis §5.1)";
  parameter Types.HeadingIntegralGain headingKi = 300 "Heading PID integral gain (thesis §5.2)";
  parameter Types.HeadingDerivativeGain headingKd = 50 "Heading PID derivative gain (thesis §5.3)";
  parameter Types.Time pidTf = 0.05 "Derivative filter time constant of both PIDs (design choice of this library)";
  parameter Types.Time pidTtrack = 0.5 "Bumpless-transfer tracking time constant of both PIDs (design choice of this library)";
  parameter Types.Voltage pidUmax = 5 "Output limit of both PIDs (the thrusters' +-5 V input range, thesis §4)";
  parameter Boolean pidAntiWindup = true "= true, if both PIDs use conditional-integration anti-windup; false = the thesis' plain integral";
  annotation(Documentation(info="<html>
<p>Published for the KAXAN (thesis §2.5): m = 108 kg, envelope 1.1 &times; 0.65 &times; 0.5 m,
the thruster curves and positions, the controller gains. Everything else is estimated
(<code>UsersGuide.ParameterEstimation</code>) or calibrated (<code>UsersGuide.Calibration</code>);
each field's description names which.</p>
</html>"));
end Kaxan;
