within KaxanROV;
package Environment "Sea current (thesis §2.4)"
  annotation(Documentation(info="<html><p>Environmental disturbances. Only the irrotational,
slowly varying sea current of thesis §2.4 is modelled (no waves: the KAXAN is a
submerged vehicle).</p></html>"));
end Environment;
