<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Fmi3Oscillator" instantiationToken="{fmi3-oscillator}"
    description="x'' = -w^2 x + u; Co-Simulation steps with the exact solution for u held">
  <ModelExchange modelIdentifier="Fmi3Oscillator"/>
  <CoSimulation modelIdentifier="Fmi3Oscillator" canHandleVariableCommunicationStepSize="true"/>
  <UnitDefinitions>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
  </UnitDefinitions>
  <DefaultExperiment startTime="0" stopTime="5" tolerance="1e-8" stepSize="0.01"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="x" valueReference="1" causality="output" variability="continuous" initial="calculated" unit="m"/>
    <Float64 name="v" valueReference="2" causality="output" variability="continuous" initial="calculated" unit="m/s"/>
    <Float64 name="der(x)" valueReference="3" causality="local" variability="continuous" initial="calculated" derivative="1"/>
    <Float64 name="der(v)" valueReference="4" causality="local" variability="continuous" initial="calculated" derivative="2"/>
    <Float64 name="w" valueReference="5" causality="parameter" variability="fixed" start="3"/>
    <Float64 name="u" valueReference="6" causality="input" variability="continuous" start="0"/>
    <Float64 name="x0" valueReference="7" causality="parameter" variability="fixed" start="1"/>
    <Float64 name="v0" valueReference="8" causality="parameter" variability="fixed" start="0"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="1" dependencies=""/>
    <Output valueReference="2" dependencies=""/>
    <ContinuousStateDerivative valueReference="3" dependencies="2"/>
    <ContinuousStateDerivative valueReference="4" dependencies="1 6"/>
  </ModelStructure>
</fmiModelDescription>
