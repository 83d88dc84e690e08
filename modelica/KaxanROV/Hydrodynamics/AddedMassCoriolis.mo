within KaxanROV.Hydrodynamics;
block AddedMassCoriolis "Added-mass Coriolis-centripetal load -C_A(nu_r)*nu_r (thesis §2.3.2, §2.3.5)"
  parameter Types.AddedMass X_udot "Added mass in surge, X_udot";
  parameter Types.AddedMass Y_vdot "Added mass in sway, Y_vdot";
  parameter Types.AddedMass Z_wdot "Added mass in heave, Z_wdot";
  parameter Types.AddedMomentOfInertia K_pdot "Added inertia in roll, K_pdot";
  parameter Types.AddedMomentOfInertia M_qdot "Added inertia in pitch, M_qdot";
  parameter Types.AddedMomentOfInertia N_rdot "Added inertia in yaw, N_rdot";
  final parameter Real M_A[6,6] = diagonal({-X_udot, -Y_vdot, -Z_wdot, -K_pdot, -M_qdot, -N_rdot}) "Added-mass matrix M_A (diagonal, §2.3.5)";
  Interfaces.RealInput nu_r[6] "Velocity relative to the water, nu - nu_c";
  Interfaces.RealOutput tau[6] "Load -C_A(nu_r)*nu_r on the vehicle";
equation
  tau = -Functions.coriolisForce(M_A, nu_r);
  annotation(Documentation(info="<html>
<p>C<sub>A</sub>(&nu;<sub>r</sub>) is the Kirchhoff form of M<sub>A</sub> (Fossen 1994 eq. 2.112);
for the diagonal M<sub>A</sub> it is the matrix printed in thesis §2.3.5 and coded in appendix E.2
(which is skew-symmetric and agrees with this block), evaluated at the relative velocity
&nu;<sub>r</sub> as in eq. 2.18.</p>
</html>"));
end AddedMassCoriolis;
