<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="msd_me2" guid="{5d0c7a52-3f1e-4c1b-9e0a-msd-me2-0001}"
  description="Mass-spring-damper m x'' + c x' + k x = f, Model Exchange and co-simulation (native C, written by the ftc-fmu test suite)"
  generationTool="hand-written" variableNamingConvention="flat" numberOfEventIndicators="2">
  <ModelExchange modelIdentifier="msd_me2" canGetAndSetFMUstate="true" canNotUseMemoryManagementFunctions="true"/>
  <CoSimulation modelIdentifier="msd_me2" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUstate="true"
    canNotUseMemoryManagementFunctions="true"/>
  <UnitDefinitions>
    <Unit name="kg"><BaseUnit kg="1"/></Unit>
    <Unit name="N.s/m"><BaseUnit kg="1" s="-1"/></Unit>
    <Unit name="N/m"><BaseUnit kg="1" s="-2"/></Unit>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
    <Unit name="N"><BaseUnit kg="1" m="1" s="-2"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
  </UnitDefinitions>
  <DefaultExperiment startTime="0" stopTime="10" stepSize="0.001"/>
  <ModelVariables>
    <ScalarVariable name="m" valueReference="0" causality="parameter" variability="fixed" description="mass"><Real start="1" min="1e-9" max="1e9" unit="kg"/></ScalarVariable>
    <ScalarVariable name="c" valueReference="1" causality="parameter" variability="fixed" description="viscous damping coefficient"><Real start="0.4" min="0" max="1e9" unit="N.s/m"/></ScalarVariable>
    <ScalarVariable name="k" valueReference="2" causality="parameter" variability="fixed" description="spring stiffness"><Real start="4" min="0" max="1e12" unit="N/m"/></ScalarVariable>
    <ScalarVariable name="x0" valueReference="3" causality="parameter" variability="fixed" description="initial position"><Real start="1" min="-1e6" max="1e6" unit="m"/></ScalarVariable>
    <ScalarVariable name="v0" valueReference="4" causality="parameter" variability="fixed" description="initial velocity"><Real start="0" min="-1e6" max="1e6" unit="m/s"/></ScalarVariable>
    <ScalarVariable name="f" valueReference="5" causality="input" variability="continuous" description="external force on the mass"><Real start="0" unit="N"/></ScalarVariable>
    <ScalarVariable name="x" valueReference="6" causality="output" variability="continuous" initial="calculated" description="position"><Real unit="m"/></ScalarVariable>
    <ScalarVariable name="v" valueReference="7" causality="output" variability="continuous" initial="calculated" description="velocity"><Real unit="m/s"/></ScalarVariable>
    <ScalarVariable name="der_x" valueReference="8" causality="local" variability="continuous" initial="calculated" description="der(x)"><Real unit="m/s" derivative="7"/></ScalarVariable>
    <ScalarVariable name="der_v" valueReference="9" causality="local" variability="continuous" initial="calculated" description="der(v)"><Real unit="m/s2" derivative="8"/></ScalarVariable>
    <ScalarVariable name="a" valueReference="10" causality="output" variability="continuous" initial="calculated" description="acceleration (reads the current force)"><Real unit="m/s2"/></ScalarVariable>
    <ScalarVariable name="crossings" valueReference="11" causality="output" variability="discrete" initial="calculated" description="sign changes of x (state events)"><Integer/></ScalarVariable>
    <ScalarVariable name="bounces" valueReference="12" causality="output" variability="discrete" initial="calculated" description="impacts on the wall (state events that reset v)"><Integer/></ScalarVariable>
    <ScalarVariable name="wall" valueReference="13" causality="parameter" variability="fixed" description="position of a wall below the mass (v := -e v when x falls below it)"><Real start="-1e300" unit="m"/></ScalarVariable>
    <ScalarVariable name="e" valueReference="14" causality="parameter" variability="fixed" description="coefficient of restitution of the wall"><Real start="0.8" min="0" max="1"/></ScalarVariable>
    <ScalarVariable name="substeps" valueReference="15" causality="parameter" variability="fixed" description="RK4 sub-steps per doStep (co-simulation only)"><Integer start="10" min="1" max="100000"/></ScalarVariable>
    <ScalarVariable name="fail_at" valueReference="16" causality="parameter" variability="fixed" description="test hook: the derivatives fail from this time on"><Real start="1e300" unit="s"/></ScalarVariable>
    <ScalarVariable name="kick_at" valueReference="20" causality="parameter" variability="fixed" description="time of the time event v := v + kick"><Real start="1e300" unit="s"/></ScalarVariable>
    <ScalarVariable name="kick" valueReference="21" causality="parameter" variability="fixed" description="velocity added at kick_at"><Real start="0" unit="m/s"/></ScalarVariable>
    <ScalarVariable name="locked" valueReference="23" causality="input" variability="discrete" description="Model Exchange: while true the mass is held (der(x) = der(v) = 0); settable in event mode only (co-simulation: ignored)"><Boolean start="false"/></ScalarVariable>
    <ScalarVariable name="kicks" valueReference="22" causality="output" variability="discrete" initial="calculated" description="time events handled"><Integer/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="7" dependencies="7"/>
      <Unknown index="8" dependencies="8"/>
      <Unknown index="11" dependencies="6 7 8"/>
      <Unknown index="12" dependencies=""/>
      <Unknown index="13" dependencies=""/>
      <Unknown index="21" dependencies=""/>
    </Outputs>
    <Derivatives>
      <Unknown index="9" dependencies="8"/>
      <Unknown index="10" dependencies="6 7 8"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="7"/>
      <Unknown index="8"/>
      <Unknown index="9"/>
      <Unknown index="10"/>
      <Unknown index="11"/>
      <Unknown index="12"/>
      <Unknown index="13"/>
      <Unknown index="21"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
