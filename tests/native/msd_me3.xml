<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="msd_me3" instantiationToken="{0e6f6c1a-8c0b-4d2e-a3b5-msd-me3-0001}"
  description="Mass-spring-damper m x'' + c x' + k x = f, FMI 3.0 Model Exchange (native C, written by the ftc-fmu test suite)"
  generationTool="hand-written" variableNamingConvention="flat">
  <ModelExchange modelIdentifier="msd_me3" canGetAndSetFMUState="true" canSerializeFMUState="false"/>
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
    <Float64 name="time" valueReference="19" causality="independent" variability="continuous" unit="s" description="simulation time"/>
    <Float64 name="m" valueReference="0" causality="parameter" variability="fixed" start="1" min="1e-9" max="1e9" unit="kg" description="mass"/>
    <Float64 name="c" valueReference="1" causality="parameter" variability="fixed" start="0.4" min="0" max="1e9" unit="N.s/m" description="viscous damping coefficient"/>
    <Float64 name="k" valueReference="2" causality="parameter" variability="fixed" start="4" min="0" max="1e12" unit="N/m" description="spring stiffness"/>
    <Float64 name="x0" valueReference="3" causality="parameter" variability="fixed" start="1" min="-1e6" max="1e6" unit="m" description="initial position"/>
    <Float64 name="v0" valueReference="4" causality="parameter" variability="fixed" start="0" min="-1e6" max="1e6" unit="m/s" description="initial velocity"/>
    <Float64 name="f" valueReference="5" causality="input" variability="continuous" start="0" unit="N" description="external force on the mass"/>
    <Float64 name="x" valueReference="6" causality="output" variability="continuous" initial="calculated" unit="m" description="position"/>
    <Float64 name="v" valueReference="7" causality="output" variability="continuous" initial="calculated" unit="m/s" description="velocity"/>
    <Float64 name="der_x" valueReference="8" causality="local" variability="continuous" initial="calculated" unit="m/s" derivative="6" description="der(x)"/>
    <Float64 name="der_v" valueReference="9" causality="local" variability="continuous" initial="calculated" unit="m/s2" derivative="7" description="der(v)"/>
    <Float64 name="a" valueReference="10" causality="output" variability="continuous" initial="calculated" unit="m/s2" description="acceleration (reads the current force)"/>
    <Int32 name="crossings" valueReference="11" causality="output" variability="discrete" initial="calculated" description="sign changes of x (state events)"/>
    <Int32 name="bounces" valueReference="12" causality="output" variability="discrete" initial="calculated" description="impacts on the wall (state events that reset v)"/>
    <Float64 name="wall" valueReference="13" causality="parameter" variability="fixed" start="-1e300" unit="m" description="position of a wall below the mass (v := -e v when x falls below it)"/>
    <Float64 name="e" valueReference="14" causality="parameter" variability="fixed" start="0.8" min="0" max="1" description="coefficient of restitution of the wall"/>
    <Float64 name="fail_at" valueReference="16" causality="parameter" variability="fixed" start="1e300" unit="s" description="test hook: the derivatives fail from this time on"/>
    <Float64 name="kick_at" valueReference="20" causality="parameter" variability="fixed" start="1e300" unit="s" description="time of the time event v := v + kick"/>
    <Float64 name="kick" valueReference="21" causality="parameter" variability="fixed" start="0" unit="m/s" description="velocity added at kick_at"/>
    <Boolean name="locked" valueReference="23" causality="input" variability="discrete" start="false" description="Model Exchange: while true the mass is held (der(x) = der(v) = 0); settable in event mode only"/>
    <Int32 name="kicks" valueReference="22" causality="output" variability="discrete" initial="calculated" description="time events handled"/>
    <Float64 name="z_zero" valueReference="17" causality="local" variability="continuous" initial="calculated" unit="m" description="event indicator x"/>
    <Float64 name="z_wall" valueReference="18" causality="local" variability="continuous" initial="calculated" unit="m" description="event indicator x - wall"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="6" dependencies="6"/>
    <Output valueReference="7" dependencies="7"/>
    <Output valueReference="10" dependencies="5 6 7"/>
    <Output valueReference="11" dependencies=""/>
    <Output valueReference="12" dependencies=""/>
    <Output valueReference="22" dependencies=""/>
    <ContinuousStateDerivative valueReference="8" dependencies="7"/>
    <ContinuousStateDerivative valueReference="9" dependencies="5 6 7"/>
    <InitialUnknown valueReference="6"/>
    <InitialUnknown valueReference="7"/>
    <InitialUnknown valueReference="8"/>
    <InitialUnknown valueReference="9"/>
    <InitialUnknown valueReference="10"/>
    <InitialUnknown valueReference="11"/>
    <InitialUnknown valueReference="12"/>
    <InitialUnknown valueReference="22"/>
    <EventIndicator valueReference="17" dependencies="6"/>
    <EventIndicator valueReference="18" dependencies="6"/>
  </ModelStructure>
</fmiModelDescription>
