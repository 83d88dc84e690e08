within KaxanROV.Functions;
function currentProfile "Current velocity at a depth from a table of depth -> speed and direction, interpolated, constant beyond its ends"
  input Real z "Depth (NED z, positive down), m";
  input Integer n "Rows of the table in use (0: no profile, the result is 0)";
  input Real depth[:] "Depths of the rows, strictly increasing over the first n, m";
  input Real speed[size(depth, 1)] "Current speed at each depth, m/s";
  input Real alpha[size(depth, 1)] "Angle of attack at each depth, rad";
  input Real beta[size(depth, 1)] "Sideslip angle (horizontal direction it flows to) at each depth, rad";
  output Real v[3] "Current velocity in NED {north, east, down}, m/s";
protected
  Real a[3] "Velocity of the row above";
  Real b[3] "Velocity of the row below";
  Real f "Where z lies between the two rows, 0 .. 1";
  Real vn;
  Real ve;
  Real vd;
algorithm
  vn := 0;
  ve := 0;
  vd := 0;
  if noEvent(n >= 1) then
    a := currentNED(speed[1], alpha[1], beta[1]);
    vn := a[1];
    ve := a[2];
    vd := a[3];
    for i in 1:size(depth, 1) - 1 loop
      if noEvent(i < n and z > depth[i]) then
        b := currentNED(speed[i + 1], alpha[i + 1], beta[i + 1]);
        if noEvent(z >= depth[i + 1]) then
          vn := b[1];
          ve := b[2];
          vd := b[3];
        else
          a := currentNED(speed[i], alpha[i], beta[i]);
          f := (z - depth[i])/(depth[i + 1] - depth[i]);
          vn := a[1] + f*(b[1] - a[1]);
          ve := a[2] + f*(b[2] - a[2]);
          vd := a[3] + f*(b[3] - a[3]);
        end if;
      end if;
    end for;
  end if;
  v := {vn, ve, vd};
  annotation(Documentation(info="<html>
<p>A depth-stratified current (as DAVE's and UUV Simulator's current profiles): each row gives the
current at its depth as speed and direction (thesis eq. 2.19, <code>currentNED</code>). Between two
rows the velocity <i>vector</i> is interpolated linearly in depth, so a current that turns with depth
turns smoothly and one that reverses passes through slack water (interpolating the angles would
swing it through every direction between); above the first row and below the last it is that
row's. Continuous in z with kinks at the rows (no events). With n = 0 the result is exactly 0,
and nothing but that test is evaluated (the profile costs nothing when it is off: the test is
inside the function, because rumoca 0.10.2 fixes at translation a parameter that chooses between
an equation's branches).</p>
</html>"));
end currentProfile;
