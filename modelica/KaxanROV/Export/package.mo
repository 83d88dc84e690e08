within KaxanROV;
package Export "Signal-only top levels compiled into FMUs"
  annotation(Documentation(info="<html><p>Models with plain top-level inputs, outputs and
parameters (the MSL <code>Translational.Examples.Utilities.DirectMass</code> \"to FMU\"
pattern). Their variable names are the FMI interface: see <code>fmus/KaxanROV.md</code>.</p></html>"));
end Export;
