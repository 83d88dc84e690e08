within KaxanROV.Functions;
function wrapAngle "Wrap an angle to (-pi, pi]"
  input Real angle "Angle, rad";
  output Real wrapped "atan2(sin(angle), cos(angle)), in (-pi, pi]";
algorithm
  wrapped := atan2(sin(angle), cos(angle));
  annotation(Documentation(info="<html>
<p>Smallest signed angle equivalent to <code>angle</code> (Fossen's <code>ssa</code>), used for
the heading error &psi;<sub>d</sub> - &psi; so that the heading controller turns the short way
round. The thesis (§3.6.4) uses the raw difference &epsilon; = &psi;<sub>d</sub> - &psi;, which
after one full turn makes the controller unwind 360&deg;; this library fixes that.</p>
</html>"));
end wrapAngle;
