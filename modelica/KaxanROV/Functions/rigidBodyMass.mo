within KaxanROV.Functions;
function rigidBodyMass "Rigid-body inertia matrix M_RB (thesis eq. 2.11)"
  input Real m "Mass, kg";
  input Real I0[3] "Principal moments of inertia {Ix, Iy, Iz} about the body origin, kg.m2";
  input Real rG[3] "Centre of gravity {xG, yG, zG} in the body frame, m";
  output Real M_RB[6,6] "M_RB = [m*I3, -m*S(rG); m*S(rG), I0]";
algorithm
  M_RB := {{m, 0.0, 0.0, 0.0, m*rG[3], -m*rG[2]},
           {0.0, m, 0.0, -m*rG[3], 0.0, m*rG[1]},
           {0.0, 0.0, m, m*rG[2], -m*rG[1], 0.0},
           {0.0, -m*rG[3], m*rG[2], I0[1], 0.0, 0.0},
           {m*rG[3], 0.0, -m*rG[1], 0.0, I0[2], 0.0},
           {-m*rG[2], m*rG[1], 0.0, 0.0, 0.0, I0[3]}};
  annotation(Documentation(info="<html>
<p>Thesis eq. 2.11 (Fossen 1994 eq. 2.91) with a general centre of gravity
r<sub>G</sub> and I<sub>0</sub> = diag(I<sub>x</sub>, I<sub>y</sub>, I<sub>z</sub>)
(products of inertia zero). M<sub>RB</sub> = [m I<sub>3</sub>, -m S(r<sub>G</sub>);
m S(r<sub>G</sub>), I<sub>0</sub>].</p>
<p>Note: the thesis prints entry (3,5) as +m x<sub>G</sub> and (5,3) as -m x<sub>G</sub>;
-m S(r<sub>G</sub>) gives (3,5) = -m x<sub>G</sub> and (5,3) = -m x<sub>G</sub> (symmetric), which
is what is implemented.</p>
</html>"));
end rigidBodyMass;
