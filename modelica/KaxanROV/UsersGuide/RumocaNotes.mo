within KaxanROV.UsersGuide;
class RumocaNotes "How the Modelica code fits rumoca 0.10.2's FMI profile"
  annotation(Documentation(info="<html>
<p>The library is standard Modelica (it should load in OpenModelica too). Constructs chosen to
fit rumoca 0.10.2's FMI C profile:</p>
<ul>
<li><b>No events:</b> every <code>abs</code>, <code>if</code> and relation on a continuous value is
inside <code>noEvent</code> (thruster curves, saturation, anti-windup, damping).</li>
<li><b>Functions build matrices as array literals.</b> Slices (<code>M[1:3,1:3]</code>),
<code>zeros()</code> and element-wise assignment of a matrix output inside a function are
refused by the C generator (\"unsupported-feature: tensor project_slice / tensor map\");
the functions therefore compute intermediate vectors/matrices in protected variables and return
an explicit literal. A function returning a matrix must be assigned to a variable
(<code>C_RB = coriolisMatrix(M_RB, nu)</code>) before it multiplies a vector.</li>
<li><b>No Boolean connectors:</b> a Boolean input passed to a component creates a discrete
equation fed by an input, which the profile refuses. The hold switches are Booleans only at the
FMU top level and enter the blocks as Real 0/1 signals.</li>
<li><b>No structural parameter branches:</b> <code>if T &gt; 0 then der(F) = ... else F = ...</code>
would freeze T at translation (rumoca warning WD001). The thruster lag and the PID bias bleed-off
are switched with parameter-valued weights instead, so <code>thruster_T</code> and the gains stay
tunable FMU parameters.</li>
<li><b>No initial equations:</b> initial states are set with <code>start</code> + <code>fixed = true</code>
(e.g. the derivative filter starts at the measured value through a <code>yStart</code> parameter
bound to <code>z_start</code>/<code>psi_start</code>).</li>
</ul>
</html>"));
end RumocaNotes;
