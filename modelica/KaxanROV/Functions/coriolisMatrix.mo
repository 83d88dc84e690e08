within KaxanROV.Functions;
function coriolisMatrix "Skew-symmetric Coriolis-centripetal matrix C(nu) of an inertia matrix (Kirchhoff form)"
  input Real M[6,6] "Symmetric inertia matrix (M_RB or M_A)";
  input Real nu[6] "Velocity {u, v, w, p, q, r} (nu for C_RB, nu_r for C_A)";
  output Real C[6,6] "C(nu) = [0, -S(M11*nu1 + M12*nu2); -S(M11*nu1 + M12*nu2), -S(M21*nu1 + M22*nu2)]";
protected
  Real h[6] = M*nu "Momentum {M11*nu1 + M12*nu2, M21*nu1 + M22*nu2}";
  Real S1[3,3] = skew({h[1], h[2], h[3]}) "S(M11*nu1 + M12*nu2)";
  Real S2[3,3] = skew({h[4], h[5], h[6]}) "S(M21*nu1 + M22*nu2)";
algorithm
  C := {{0.0, 0.0, 0.0, -S1[1,1], -S1[1,2], -S1[1,3]},
        {0.0, 0.0, 0.0, -S1[2,1], -S1[2,2], -S1[2,3]},
        {0.0, 0.0, 0.0, -S1[3,1], -S1[3,2], -S1[3,3]},
        {-S1[1,1], -S1[1,2], -S1[1,3], -S2[1,1], -S2[1,2], -S2[1,3]},
        {-S1[2,1], -S1[2,2], -S1[2,3], -S2[2,1], -S2[2,2], -S2[2,3]},
        {-S1[3,1], -S1[3,2], -S1[3,3], -S2[3,1], -S2[3,2], -S2[3,3]}};
  annotation(Documentation(info="<html>
<p>Fossen (1994) Theorem 2.2 / eq. 2.99 (Kirchhoff's equations): for any symmetric positive
inertia matrix M = [M<sub>11</sub> M<sub>12</sub>; M<sub>21</sub> M<sub>22</sub>],</p>
<pre>  C(nu) = [ 0,                          -S(M11 nu1 + M12 nu2) ;
           -S(M11 nu1 + M12 nu2),       -S(M21 nu1 + M22 nu2) ]</pre>
<p>is skew-symmetric, C = -C<sup>T</sup>, so nu<sup>T</sup> C(nu) nu = 0: the Coriolis and
centripetal terms do no work. Used twice:</p>
<ul>
<li>C<sub>RB</sub>(&nu;) = coriolisMatrix(M<sub>RB</sub>, &nu;) (thesis §2.3.2);</li>
<li>C<sub>A</sub>(&nu;<sub>r</sub>) = coriolisMatrix(M<sub>A</sub>, &nu;<sub>r</sub>); with the
diagonal M<sub>A</sub> this is exactly the thesis §2.3.5 matrix (e.g. entry (1,5) =
-Z<sub>&#7819;</sub> w, (4,6) = M<sub>q&#775;</sub> q).</li>
</ul>
<p><b>Thesis appendix E.1 is not skew-symmetric.</b> Its <code>fill_matrix_c</code> (written for
r<sub>G</sub> = 0) has both off-diagonal 3&times;3 blocks right (-m S(&nu;<sub>1</sub>)), but the
lower-right block is {0, -Iz r, -Iy q; -Iz r, 0, -Ix p; -Iy q, -Ix p, 0}, which is
<i>symmetric</i>. The correct block -S(I<sub>0</sub>&nu;<sub>2</sub>) is
{0, Iz r, -Iy q; -Iz r, 0, Ix p; Iy q, -Ix p, 0}: entries <b>(4,5)</b> = -I<sub>z</sub> r,
<b>(5,6)</b> = -I<sub>x</sub> p and <b>(6,4)</b> = -I<sub>y</sub> q of E.1 have the wrong sign
(should be +I<sub>z</sub> r, +I<sub>x</sub> p, +I<sub>y</sub> q). With the symmetric block
&nu;<sup>T</sup>C<sub>RB</sub>&nu; = -2 (I<sub>x</sub> + I<sub>y</sub> + I<sub>z</sub>) p q r &ne; 0,
i.e. the Coriolis term does work in combined roll/pitch/yaw motion. (E.1 also reads
<code>Ww</code> for <code>ww</code> in row 2.) The correct matrix for r<sub>G</sub> = 0 is</p>
<pre>  [ 0    0    0    0     m w  -m v ]
  [ 0    0    0   -m w   0     m u ]
  [ 0    0    0    m v  -m u   0   ]
  [ 0    m w -m v  0     Iz r -Iy q ]
  [-m w  0    m u -Iz r  0     Ix p ]
  [ m v -m u  0    Iy q -Ix p  0   ]</pre>
<p>This library uses Fossen's form above for any r<sub>G</sub>.</p>
</html>"));
end coriolisMatrix;
