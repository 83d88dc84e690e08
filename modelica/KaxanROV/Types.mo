within KaxanROV;
package Types "SI types used by the library (a small subset of Modelica.Units.SI)"
  type Time = Real(final quantity="Time", final unit="s") "Time";
  type Frequency = Real(final quantity="Frequency", final unit="1/s") "Frequency";
  type Length = Real(final quantity="Length", final unit="m") "Length";
  type Position = Real(final quantity="Length", final unit="m") "Position";
  type Distance = Real(final quantity="Length", final unit="m", min=0) "Distance";
  type Velocity = Real(final quantity="Velocity", final unit="m/s") "Velocity";
  type Acceleration = Real(final quantity="Acceleration", final unit="m/s2") "Acceleration";
  type Angle = Real(final quantity="Angle", final unit="rad", displayUnit="deg") "Angle";
  type AngularVelocity = Real(final quantity="AngularVelocity", final unit="rad/s") "Angular velocity";
  type AngularAcceleration = Real(final quantity="AngularAcceleration", final unit="rad/s2") "Angular acceleration";
  type Mass = Real(final quantity="Mass", final unit="kg", min=0) "Mass";
  type MomentOfInertia = Real(final quantity="MomentOfInertia", final unit="kg.m2") "Moment of inertia";
  type Density = Real(final quantity="Density", final unit="kg/m3", min=0) "Density";
  type Volume = Real(final quantity="Volume", final unit="m3", min=0) "Volume";
  type Force = Real(final quantity="Force", final unit="N") "Force";
  type Torque = Real(final quantity="Torque", final unit="N.m") "Torque";
  type Voltage = Real(final quantity="ElectricPotential", final unit="V") "Voltage";
  type TranslationalSpringConstant = Real(final quantity="TranslationalSpringConstant", final unit="N/m") "Translational spring constant";
  type TranslationalDampingConstant = Real(final quantity="TranslationalDampingConstant", final unit="N.s/m") "Translational damping constant";
  type Acceleration_g = Real(final quantity="Acceleration", final unit="m/s2", min=0) "Gravitational acceleration";
  type AddedMass = Real(final quantity="Mass", final unit="kg") "Added mass (hydrodynamic derivative, SNAME sign: negative)";
  type AddedMomentOfInertia = Real(final quantity="MomentOfInertia", final unit="kg.m2") "Added moment of inertia (hydrodynamic derivative, SNAME sign: negative)";
  type RotationalDampingConstant = Real(final quantity="RotationalDampingConstant", final unit="N.m.s/rad") "Linear rotational damping coefficient";
  type QuadraticTranslationalDamping = Real(final quantity="QuadraticTranslationalDamping", final unit="N.s2/m2") "Quadratic translational damping coefficient";
  type QuadraticRotationalDamping = Real(final quantity="QuadraticRotationalDamping", final unit="N.m.s2/rad2") "Quadratic rotational damping coefficient";
  type DepthProportionalGain = Real(final unit="V/m") "Proportional gain of the depth controller";
  type DepthIntegralGain = Real(final unit="V/(m.s)") "Integral gain of the depth controller";
  type DepthDerivativeGain = Real(final unit="V.s/m") "Derivative gain of the depth controller";
  type HeadingProportionalGain = Real(final unit="V/rad") "Proportional gain of the heading controller";
  type HeadingIntegralGain = Real(final unit="V/(rad.s)") "Integral gain of the heading controller";
  type HeadingDerivativeGain = Real(final unit="V.s/rad") "Derivative gain of the heading controller";
  annotation(Documentation(info="<html><p>The SI types of the library, declared once so every
declaration carries its unit (the Modelica Standard Library's <code>Modelica.Units.SI</code>
pattern, without depending on it).</p></html>"));
end Types;
