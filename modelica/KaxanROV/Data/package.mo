within KaxanROV;
package Data "Vehicle data: every parameter value once, with its source"
  constant Kaxan kaxan "The KAXAN data set (the defaults of record Kaxan), for parameter bindings";
  constant TrainingSite site "The training site (the defaults of record TrainingSite), for parameter bindings";
  constant Umbilical umbilical "The umbilical (the defaults of record Umbilical), for parameter bindings";
  constant Sea sea "The sea current's profile and variation (the defaults of record Sea: none), for parameter bindings";
  annotation(Documentation(info="<html>
<p>The one home of the vehicle's numbers. <code>Kaxan</code> is a parameter record in the style
of the Modelica Standard Library's parameter records: each field's description says where its
value comes from (the thesis, an estimate of <code>UsersGuide.ParameterEstimation</code>, or a
calibration of <code>UsersGuide.Calibration</code>).</p>
<p><code>Vehicles.Kaxan</code> takes a <code>Kaxan</code> record (<code>data</code>) and hands
its fields to its components; <code>Export.KaxanROV</code> binds each FMU parameter's default to
the constant <code>kaxan</code> (the record's defaults) and passes the FMU parameters to the
vehicle's record. Editing a value in <code>Kaxan.mo</code> and running <code>kaxan build</code>
therefore changes the FMU's start value.</p>
</html>"));
end Data;
