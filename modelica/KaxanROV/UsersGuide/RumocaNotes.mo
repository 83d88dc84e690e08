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
<li><b>No jumps on a sliding surface:</b> without events, a right-hand side that jumps where
the solution slides along the switching surface cannot be integrated: rumoca's error-controlled
co-simulation step shrinks its substeps to 10<sup>-7</sup> s and gives up, CVODE stops with
"mxstep steps taken". The PID's conditional-integration anti-windup did this (heading hold
with the lateral thruster saturated, tolerance &le; 10<sup>-8</sup>); its switch is now
<code>Functions.smoothStep</code> over 0.05 V past the limit (<code>Control.PID</code>).</li>
</ul>
<p><b>Post-processing.</b> <code>kaxan build</code> patches the generated C and
modelDescription.xml where rumoca 0.10.2's output falls short of the FMI standard or of
importers (each patch checks its anchor in rumoca's output and stops the build if it moved):
messages with the instance name and declared categories, loggingOn honoured, a message for every
fmi2Error; <code>x_start .. psi_start</code> fixed instead of falsely tunable; a substep budget
that scales with the step and fails with fmi2Error and a message instead of an endless
fmi2Discard; FMU state get/set/free and serialization with the capability flags. It links the
binaries against libm (linux64) and cross-compiles win64 ones with mingw-w64, and emits FMI 3.0
FMUs beside the FMI 2.0 ones. The notes for upstreaming each change are in
<code>runner/fmi/PATCHES.md</code>.</p>
</html>"));
end RumocaNotes;
