within KaxanROV;
package Control "PID depth and heading hold (thesis §3.6.4, ch. 4-5)"
  annotation(Documentation(info="<html>
<p>One <code>PID</code> block (limited output, conditional-integration anti-windup, filtered
derivative on the measurement, enable input with bumpless transfer), used by
<code>DepthHold</code> (thruster 4, thesis ch. 4) and <code>HeadingHold</code> (thruster 3,
thesis ch. 5, with a wrapped heading error).</p>
</html>"));
end Control;
