<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Fmi3Ball" instantiationToken="{fmi3-ball}"
    description="A bouncing ball with restitution e; rests once the rebound is slower than v_min">
  <ModelExchange modelIdentifier="Fmi3Ball"/>
  <CoSimulation modelIdentifier="Fmi3Ball" canHandleVariableCommunicationStepSize="true"/>
  <UnitDefinitions>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
  </UnitDefinitions>
  <DefaultExperiment startTime="0" stopTime="3" tolerance="1e-8" stepSize="0.01"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="h" valueReference="1" causality="output" variability="continuous" initial="calculated" unit="m"/>
    <Float64 name="v" valueReference="2" causality="output" variability="continuous" initial="calculated" unit="m/s"/>
    <Float64 name="der(h)" valueReference="3" causality="local" variability="continuous" initial="calculated" derivative="1"/>
    <Float64 name="der(v)" valueReference="4" causality="local" variability="continuous" initial="calculated" derivative="2"/>
    <Float64 name="g" valueReference="5" causality="parameter" variability="fixed" start="9.81"/>
    <Float64 name="e" valueReference="6" causality="parameter" variability="fixed" start="0.7"/>
    <Float64 name="h0" valueReference="7" causality="parameter" variability="fixed" start="1"/>
    <Int32 name="bounces" valueReference="8" causality="output" variability="discrete" initial="calculated"/>
    <Float64 name="z" valueReference="9" causality="local" variability="continuous" initial="calculated"/>
    <Float64 name="v_min" valueReference="10" causality="parameter" variability="fixed" start="0.1"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="1" dependencies=""/>
    <Output valueReference="2" dependencies=""/>
    <Output valueReference="8" dependencies=""/>
    <ContinuousStateDerivative valueReference="3" dependencies="2"/>
    <ContinuousStateDerivative valueReference="4" dependencies=""/>
    <EventIndicator valueReference="9" dependencies="1"/>
  </ModelStructure>
</fmiModelDescription>
