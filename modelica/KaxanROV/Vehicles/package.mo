within KaxanROV;
package Vehicles "Assembled vehicle models"
  annotation(Documentation(info="<html><p><code>Kaxan</code>: CIDESI's KAXAN ROV, eq. 2.18 with
thrusters, sea current, depth hold and heading hold.</p></html>"));
end Vehicles;
