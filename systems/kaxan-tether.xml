<?xml version="1.0" encoding="utf-8"?>
<!-- KAXAN on a 15 m umbilical from a surface point 10 m astern (kaxan run/sweep/validate - -system).
     The vehicle starts at 5 m depth with depth and heading hold on; the tether starts straight
     between its surface end (-10, 0, 0) and the vehicle's attachment point (-0.3, 0, 4.75),
     slightly slack (10.8 m apart). Step 10 ms, the thesis' test-mode rate. -->
<OspSystemStructure xmlns="http://opensimulationplatform.com/MSMI/OSPSystemStructure" version="0.1">
  <StartTime>0.0</StartTime>
  <BaseStepSize>0.01</BaseStepSize>
  <Algorithm>fixedStep</Algorithm>
  <Simulators>
    <Simulator name="vehicle" source="../fmus/KaxanROV.fmu" stepSize="0.01">
      <InitialValues>
        <InitialValue variable="z_start"><Real value="5.0"/></InitialValue>
        <InitialValue variable="depth_ref"><Real value="5.0"/></InitialValue>
        <InitialValue variable="depth_hold"><Boolean value="true"/></InitialValue>
        <InitialValue variable="heading_hold"><Boolean value="true"/></InitialValue>
      </InitialValues>
    </Simulator>
    <Simulator name="tether" source="../fmus/Tether.fmu" stepSize="0.01">
      <InitialValues>
        <InitialValue variable="top_x0"><Real value="-10.0"/></InitialValue>
        <InitialValue variable="top_x"><Real value="-10.0"/></InitialValue>
        <InitialValue variable="rov_x0"><Real value="-0.3"/></InitialValue>
        <InitialValue variable="rov_z0"><Real value="4.75"/></InitialValue>
        <InitialValue variable="paid_out"><Real value="15.0"/></InitialValue>
      </InitialValues>
    </Simulator>
  </Simulators>
  <Connections>
    <VariableConnection><Variable simulator="vehicle" name="attach_x"/><Variable simulator="tether" name="rov_x"/></VariableConnection>
    <VariableConnection><Variable simulator="vehicle" name="attach_y"/><Variable simulator="tether" name="rov_y"/></VariableConnection>
    <VariableConnection><Variable simulator="vehicle" name="attach_z"/><Variable simulator="tether" name="rov_z"/></VariableConnection>
    <VariableConnection><Variable simulator="vehicle" name="attach_vx"/><Variable simulator="tether" name="rov_vx"/></VariableConnection>
    <VariableConnection><Variable simulator="vehicle" name="attach_vy"/><Variable simulator="tether" name="rov_vy"/></VariableConnection>
    <VariableConnection><Variable simulator="vehicle" name="attach_vz"/><Variable simulator="tether" name="rov_vz"/></VariableConnection>
    <VariableConnection><Variable simulator="tether" name="force_x"/><Variable simulator="vehicle" name="attach_Fx"/></VariableConnection>
    <VariableConnection><Variable simulator="tether" name="force_y"/><Variable simulator="vehicle" name="attach_Fy"/></VariableConnection>
    <VariableConnection><Variable simulator="tether" name="force_z"/><Variable simulator="vehicle" name="attach_Fz"/></VariableConnection>
  </Connections>
</OspSystemStructure>
