within KaxanROV.Validation.MassSpringDamper;
model Plant "Mass on a linear spring and viscous damper, driven by a force (thesis eq. 3.2)"
  import KaxanROV.Types;
  parameter Types.Mass m(min=1e-6) = 1 "Mass";
  parameter Types.TranslationalDampingConstant c(min=0) = 10 "Viscous damping coefficient";
  parameter Types.TranslationalSpringConstant k(min=0) = 20 "Spring stiffness";
  input Types.Force F "Applied force";
  output Types.Position x(start=0, fixed=true) "Position of the mass";
  output Types.Velocity v(start=0, fixed=true) "Velocity of the mass";
  output Types.Acceleration a "Acceleration of the mass";
equation
  der(x) = v;
  der(v) = a;
  m*a = F - c*v - k*x;
  annotation(Documentation(info="<html>
<p>m&middot;a + c&middot;v + k&middot;x = F (thesis eq. 3.2), solved for the acceleration as
in eq. 3.3. Starts from rest.</p>
</html>"));
end Plant;
