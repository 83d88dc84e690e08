within;
package KaxanROV "Dynamics, thrusters and control of CIDESI's KAXAN ROV (thesis eq. 2.18) for FMI export"
  annotation(version="0.3.0", versionDate="2026-12-23", Documentation(info="<html>
<p>Self-contained Modelica library of the KAXAN remotely operated vehicle, written from the
thesis <i>Towards the development of a virtual environment for operators training for the ROV
KAXAN from CIDESI</i> (Hochschule Aachen) and Fossen's <i>Guidance and Control of Ocean
Vehicles</i>. It does not use the Modelica Standard Library: the SI types it needs are in
<code>KaxanROV.Types</code>.</p>
<p>Sub-packages: <code>Types</code> (SI units), <code>Validation</code> (the thesis' §3.4
mass-spring-damper benchmark), and the vehicle model (see <code>package.order</code>).
The signal-only models under <code>Export</code> are the top levels compiled into the FMUs in
<code>fmus/</code>.</p>
<p>Version: the <code>version</code> annotation of this package (MSL style), which
<code>kaxan build</code> writes into each FMU's modelDescription <code>version</code>; raise it
when the model changes, and note it in the repository's CHANGELOG.md.</p>
</html>"));
end KaxanROV;
