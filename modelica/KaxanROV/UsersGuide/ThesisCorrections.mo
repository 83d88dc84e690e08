within KaxanROV.UsersGuide;
class ThesisCorrections "Where this library deliberately differs from the thesis"
  annotation(Documentation(info="<html>
<ol>
<li><b>C<sub>RB</sub> (appendix E.1).</b> The thesis code's rigid-body Coriolis matrix is not
skew-symmetric: in its lower-right block the entries (4,5) = -I<sub>z</sub>r, (5,6) = -I<sub>x</sub>p
and (6,4) = -I<sub>y</sub>q have the wrong sign (the block is symmetric), so
&nu;<sup>T</sup>C<sub>RB</sub>&nu; = -2(I<sub>x</sub>+I<sub>y</sub>+I<sub>z</sub>)pqr &ne; 0. The
library uses Fossen's skew-symmetric Kirchhoff form for any r<sub>G</sub>
(<code>Functions.coriolisMatrix</code>). C<sub>A</sub> (appendix E.2) is correct and identical to
the Kirchhoff form of the diagonal M<sub>A</sub>.</li>
<li><b>Heading error wrap-around (§3.6.4).</b> The thesis uses &epsilon; = &psi;<sub>d</sub> - &psi;;
here &epsilon; = atan2(sin(&psi;<sub>d</sub> - &psi;), cos(&psi;<sub>d</sub> - &psi;)), so the
vehicle turns the short way and does not unwind full turns (<code>Control.HeadingHold</code>).</li>
<li><b>Restoring forces (eq. 2.16).</b> The general g(&eta;) is implemented from its definition
-[f<sub>G</sub>+f<sub>B</sub>; r<sub>G</sub>&times;f<sub>G</sub> + r<sub>B</sub>&times;f<sub>B</sub>]; the
printed pitch row has a sign typo before (x<sub>G</sub>W - x<sub>B</sub>B)cos&theta;cos&phi; (the
thesis' own W = B special case and Fossen eq. 2.171 have +). The thesis code E.4 keeps only the
z<sub>B</sub> terms and assumes W = B; the library keeps all terms.</li>
<li><b>M<sub>RB</sub> (eq. 2.11).</b> The printed entry (3,5) = +m x<sub>G</sub> should be -m x<sub>G</sub>
(M<sub>RB</sub> is symmetric); irrelevant for the default r<sub>G</sub> = 0.</li>
<li><b>PID (§3.6.4).</b> The robust form used here: derivative on the filtered measurement instead
of the error (no derivative kick), conditional-integration anti-windup, bumpless enable. For a
constant set-point and Ki = 0 (the thesis' depth controller) it reduces to the thesis' PD law
up to the 50 ms derivative filter.</li>
<li><b>Parameters.</b> Inertias, added mass, damping and r<sub>B</sub> of the KAXAN are not
published; they are estimated and calibrated (see <code>ParameterEstimation</code>,
<code>Calibration</code>).</li>
</ol>
</html>"));
end ThesisCorrections;
