within KaxanROV.Mechanics;
block RigidBody "6-DOF rigid body with added mass: der(nu) = M^-1*(sum of loads - C_RB(nu)*nu) (thesis eq. 2.11-2.14, 2.18)"
  parameter Types.Mass m "Mass of the vehicle";
  parameter Types.MomentOfInertia Ix "Moment of inertia about the body x axis";
  parameter Types.MomentOfInertia Iy "Moment of inertia about the body y axis";
  parameter Types.MomentOfInertia Iz "Moment of inertia about the body z axis";
  parameter Types.Position rG[3] "Centre of gravity {xG, yG, zG} in the body frame";
  parameter Types.AddedMass X_udot "Added mass in surge, X_udot";
  parameter Types.AddedMass Y_vdot "Added mass in sway, Y_vdot";
  parameter Types.AddedMass Z_wdot "Added mass in heave, Z_wdot";
  parameter Types.AddedMomentOfInertia K_pdot "Added inertia in roll, K_pdot";
  parameter Types.AddedMomentOfInertia M_qdot "Added inertia in pitch, M_qdot";
  parameter Types.AddedMomentOfInertia N_rdot "Added inertia in yaw, N_rdot";
  final parameter Real M_RB[6,6] = Functions.rigidBodyMass(m, {Ix, Iy, Iz}, rG) "Rigid-body inertia matrix, eq. 2.11";
  final parameter Real M_A[6,6] = diagonal({-X_udot, -Y_vdot, -Z_wdot, -K_pdot, -M_qdot, -N_rdot}) "Added-mass matrix, diagonal form of eq. 2.13 (thesis §2.3.5)";
  final parameter Real M[6,6] = M_RB + M_A "Total inertia matrix, eq. 2.14";
  final parameter Real Minv[6,6] = Functions.inverse6(M) "Inverse of the constant inertia matrix, computed once";
  Interfaces.RealInput tau[6] "Thruster forces and moments {X, Y, Z, K, M, N}, eq. 2.17";
  Interfaces.RealInput tauAddedMassCoriolis[6] "Added-mass Coriolis load -C_A(nu_r)*nu_r";
  Interfaces.RealInput tauDamping[6] "Damping load -D(nu_r)*nu_r";
  Interfaces.RealInput tauRestoring[6] "Restoring load -g(eta)";
  Interfaces.RealInput tauExternal[6] "Contact and other external loads (seabed, structures, a tether)";
  Interfaces.RealOutput nu[6](each start = 0.0, each fixed = true) "Body-frame velocity {u, v, w, p, q, r}";
  Interfaces.RealOutput nuDot[6] "Body-frame acceleration der(nu)";
  Real tauCoriolis[6] "Rigid-body Coriolis-centripetal load C_RB(nu)*nu (Fossen's skew-symmetric form)";
equation
  tauCoriolis = Functions.coriolisForce(M_RB, nu);
  // eq. 2.18 solved for nu_dot with the inverse of the constant M (explicit, no linear system per evaluation)
  nuDot = Minv*(tau + tauAddedMassCoriolis + tauDamping + tauRestoring + tauExternal - tauCoriolis);
  der(nu) = nuDot;
  annotation(Documentation(info="<html>
<p>Thesis eq. 2.18 (Fossen 1994 eq. 3.48)</p>
<pre>  M nu_dot + C_RB(nu) nu = tau - C_A(nu_r) nu_r - D(nu_r) nu_r - g(eta)</pre>
<p>solved for &nu;&#775; in explicit form, &nu;&#775; = M<sup>-1</sup>(&tau; - C<sub>A</sub>&nu;<sub>r</sub> -
D&nu;<sub>r</sub> - g - C<sub>RB</sub>&nu;). M is constant (it depends on parameters only), so its
inverse <code>Minv</code> is a parameter computed once by <code>Functions.inverse6</code>; written
implicitly (M*der(nu) + ... = ...) the equation would be a coupled 6&times;6 algebraic block that a
tool solves, factorising the same M, at every evaluation of the model.</p>
<p>where the three hydrodynamic/hydrostatic loads on the right arrive as inputs from the
<code>Hydrodynamics</code> blocks. M = M<sub>RB</sub> + M<sub>A</sub> (eq. 2.14) with
M<sub>RB</sub> of eq. 2.11 for a general centre of gravity r<sub>G</sub> and principal inertias
I<sub>0</sub> = diag(I<sub>x</sub>, I<sub>y</sub>, I<sub>z</sub>), and the diagonal added mass
M<sub>A</sub> = -diag(X<sub>u&#775;</sub>, Y<sub>v&#775;</sub>, Z<sub>w&#775;</sub>, K<sub>p&#775;</sub>,
M<sub>q&#775;</sub>, N<sub>r&#775;</sub>) of §2.3.5 (SNAME signs: the derivatives are negative).
C<sub>RB</sub>(&nu;) is Fossen's skew-symmetric Kirchhoff form
(<code>Functions.coriolisMatrix</code>; the load C<sub>RB</sub>(&nu;)&nu; is computed without the
matrix by <code>Functions.coriolisForce</code>), not the thesis appendix E.1 matrix (which has sign
errors). The added mass is accelerated with the vehicle (d&nu;<sub>c</sub>/dt &asymp; 0, §2.4).
Default values: see <code>UsersGuide.ParameterEstimation</code>.</p>
</html>"));
end RigidBody;
