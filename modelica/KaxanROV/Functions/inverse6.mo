within KaxanROV.Functions;
function inverse6 "Inverse of a 6x6 matrix by 3x3 blocks (Schur complement), e.g. of the inertia matrix M"
  input Real M[6,6] "Matrix [A, B; C, D] whose 3x3 block A and Schur complement D - C*A^-1*B are non-singular";
  output Real Minv[6,6] "Inverse of M";
protected
  Real A[3,3] = {{M[1,1], M[1,2], M[1,3]}, {M[2,1], M[2,2], M[2,3]}, {M[3,1], M[3,2], M[3,3]}} "Upper left block";
  Real B[3,3] = {{M[1,4], M[1,5], M[1,6]}, {M[2,4], M[2,5], M[2,6]}, {M[3,4], M[3,5], M[3,6]}} "Upper right block";
  Real C[3,3] = {{M[4,1], M[4,2], M[4,3]}, {M[5,1], M[5,2], M[5,3]}, {M[6,1], M[6,2], M[6,3]}} "Lower left block";
  Real D[3,3] = {{M[4,4], M[4,5], M[4,6]}, {M[5,4], M[5,5], M[5,6]}, {M[6,4], M[6,5], M[6,6]}} "Lower right block";
  Real Ai[3,3] = inverse3(A) "Inverse of A";
  Real AiB[3,3] = Ai*B "A^-1*B";
  Real CAi[3,3] = C*Ai "C*A^-1";
  Real Si[3,3] = inverse3(D - C*AiB) "Inverse of the Schur complement S = D - C*A^-1*B";
  Real U[3,3] = -AiB*Si "Upper right block of the inverse, -A^-1*B*S^-1";
  Real L[3,3] = -Si*CAi "Lower left block of the inverse, -S^-1*C*A^-1";
  Real T[3,3] = Ai - U*CAi "Upper left block of the inverse, A^-1 + A^-1*B*S^-1*C*A^-1";
algorithm
  Minv := {{T[1,1], T[1,2], T[1,3], U[1,1], U[1,2], U[1,3]},
           {T[2,1], T[2,2], T[2,3], U[2,1], U[2,2], U[2,3]},
           {T[3,1], T[3,2], T[3,3], U[3,1], U[3,2], U[3,3]},
           {L[1,1], L[1,2], L[1,3], Si[1,1], Si[1,2], Si[1,3]},
           {L[2,1], L[2,2], L[2,3], Si[2,1], Si[2,2], Si[2,3]},
           {L[3,1], L[3,2], L[3,3], Si[3,1], Si[3,2], Si[3,3]}};
  annotation(Documentation(info="<html>
<p>Block inversion with the Schur complement S = D - C A<sup>-1</sup> B of A (Golub &amp; Van Loan,
Matrix Computations, &sect;3.2.10; Fossen's M is symmetric positive definite, so A, the
translational inertia, and S are both positive definite):</p>
<pre>  [A B; C D]^-1 = [A^-1 + A^-1 B S^-1 C A^-1,  -A^-1 B S^-1;
                   -S^-1 C A^-1,                 S^-1]</pre>
<p>with the 3&times;3 inverses in closed form (<code>inverse3</code>). Used for a parameter:
<code>Mechanics.RigidBody</code> inverts its constant inertia matrix when its parameters are set,
not at every model evaluation. Closed form rather than a pivoting loop because rumoca 0.10.2
evaluates a matrix-valued parameter binding once per element: 36 evaluations of a loop over
a 6&times;6 work matrix cost about a millisecond at every initialisation.</p>
</html>"));
end inverse6;
