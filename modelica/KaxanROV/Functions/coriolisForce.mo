within KaxanROV.Functions;
function coriolisForce "Coriolis-centripetal load C(nu)*nu of an inertia matrix, Kirchhoff form, without forming C"
  input Real M[6,6] "Symmetric inertia matrix (M_RB or M_A)";
  input Real nu[6] "Velocity {u, v, w, p, q, r} (nu for C_RB, nu_r for C_A)";
  output Real f[6] "C(nu)*nu = [-(h1 x nu2); -(h1 x nu1) - (h2 x nu2)] with [h1; h2] = M*nu";
protected
  Real h[6] = M*nu "Momentum {M11*nu1 + M12*nu2, M21*nu1 + M22*nu2}";
  Real f1[3] = -cross({h[1], h[2], h[3]}, {nu[4], nu[5], nu[6]}) "-S(h1)*nu2";
  Real f2[3] = -cross({h[1], h[2], h[3]}, {nu[1], nu[2], nu[3]}) - cross({h[4], h[5], h[6]}, {nu[4], nu[5], nu[6]}) "-S(h1)*nu1 - S(h2)*nu2";
algorithm
  f := {f1[1], f1[2], f1[3], f2[1], f2[2], f2[3]};
  annotation(Documentation(info="<html>
<p>The product of <code>coriolisMatrix</code> with the velocity, written out: with
[h<sub>1</sub>; h<sub>2</sub>] = M&nu; and S(a)b = a &times; b,</p>
<pre>  C(nu) nu = [ -S(h1) nu2 ; -S(h1) nu1 - S(h2) nu2 ]</pre>
<p>(Fossen 1994 eq. 2.99). The same load without the 6&times;6 matrix: the model needs only the
vector, and a matrix variable would be 36 more unknowns computed at every evaluation.
&nu;<sup>T</sup>C(&nu;)&nu; = 0 holds as for the matrix.</p>
</html>"));
end coriolisForce;
