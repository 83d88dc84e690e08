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
\"mxstep steps taken\". The PID's conditional-integration anti-windup did this (heading hold
with the lateral thruster saturated, tolerance &le; 10<sup>-8</sup>); its switch is now
<code>Functions.smoothStep</code> over 0.05 V past the limit (<code>Control.PID</code>).</li>
<li><b>Explicit where a tool would iterate:</b> rumoca compiles every coupled algebraic block
into a projection that evaluates each residual and each isolated variable separately (so a
function whose result feeds a block is called once per element used) and, written implicitly,
<code>M*der(nu) + C_RB*nu = ...</code> is such a 6&times;6 block. <code>Mechanics.RigidBody</code>
therefore solves eq. 2.18 with the inverse of the constant M, a parameter
(<code>Functions.inverse6</code>): the model has no algebraic loop and its evaluation is one
straight sequence of assignments. For the same reason J<sub>1</sub>(&eta;<sub>2</sub>) is evaluated
once, in <code>Mechanics.Kinematics</code>, and handed to the blocks that need it; what only an
output needs (the seabed altitude, the platform clearance) is its own function, so the model's
derivatives do not compute it; the Coriolis loads are vectors (<code>Functions.coriolisForce</code>),
not 6&times;6 matrix variables; and the contact functions skip, with a rigorous bound, the
points that cannot touch.</li>
<li><b>A parameter that chooses an equation's branch is fixed at translation</b> when the
branches depend on different variables (<code>x = if p &gt; 0 then f(state) else 0</code>;
warning WD001, and the parameter becomes a calculatedParameter). Such switches go inside the
function (<code>Functions.currentProfile</code> returns at once without rows); an <code>if</code>
whose branches depend on time alone stays tunable and is evaluated lazily, branch by branch
(<code>Environment.SeaCurrent</code>'s variations). A loop variable may index an array inside a
function only within an <code>if</code> (\"tensor map\" otherwise; <code>Functions.sumOfCosines</code>),
and <code>stream</code> is a keyword.</li>
<li><b>Matrix-valued parameter bindings are evaluated per element:</b>
<code>Minv = inverse6(M)</code> calls the function 36 times whenever the parameters are applied,
so a function used there is written in closed form (<code>inverse6</code> by 3&times;3 blocks, no
loop over a work matrix).</li>
</ul>
<p><b>Post-processing.</b> <code>kaxan build</code> patches the generated C and
modelDescription.xml where rumoca 0.10.2's output falls short of the FMI standard or of
importers (each patch checks its anchor in rumoca's output and stops the build if it moved):
messages with the instance name and declared categories, loggingOn honoured, a message for every
fmi2Error; <code>x_start .. psi_start</code> fixed instead of falsely tunable; a substep budget
that scales with the step and fails with fmi2Error and a message instead of an endless
fmi2Discard; FMU state get/set/free and serialization with the capability flags; and, for
speed, values settled once per change of the instance instead of once per value read, each
step starting from the derivative the previous one ended on and settling its end values in its
last stage, and a batch loop over doStep and getReal for sweeps (the same bits as without
them). A model whose stiffness is damping (the umbilical, <code>Export.Tether</code>) is
stepped by the Runge-Kutta-Chebyshev method instead of rumoca's Dormand-Prince
(<code>integrator = \"rkc\"</code> in fmus/manifest.toml): its overdamped axial modes, with
eigenvalues down to -6000 1/s, held Dormand-Prince to 0.5 ms substeps for stability alone, while
a Chebyshev step's stability interval grows with the square of its stages. It links the
binaries against libm (linux64) and cross-compiles win64 ones with mingw-w64, and emits FMI 3.0
FMUs beside the FMI 2.0 ones. The notes for upstreaming each change are in
<code>runner/build/PATCHES.md</code>.</p>
</html>"));
end RumocaNotes;
