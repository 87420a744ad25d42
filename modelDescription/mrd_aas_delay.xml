<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="mrd_aas_delay"
  guid="{303fcad1-bdc7-48f4-806f-54d53dce2caf}"
  description="Variable transport delay of four Real signals, u1..u4 -&gt; y1..y4: y_i(t) = u_i(t - tau(t)), linearly interpolated between communication points, the value at the start before it. The inputs set before fmi2DoStep(t, h) are the values at t + h (a sender stepped first); tau from tau_expr (an expression of t: tau1..tau3, math::sin, ...) or, when it is empty, the input tau. mode = causal never delivers older data after newer. The history holds max_delay (s) at a fixed communication step; a delay above it, negative or NaN is fmi2Error. The same delay line as the mrd-aas master&apos;s delayed connections."
  author="mrd-aas project"
  version="0.1.0"
  generationTool="fmi2-export (mrd-aas)"
  variableNamingConvention="flat"
  numberOfEventIndicators="0">
  <CoSimulation
    modelIdentifier="mrd_aas_delay"
    needsExecutionTool="false"
    canHandleVariableCommunicationStepSize="false"
    canInterpolateInputs="false"
    maxOutputDerivativeOrder="0"
    canRunAsynchronuously="false"
    canBeInstantiatedOnlyOncePerProcess="false"
    canNotUseMemoryManagementFunctions="true"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="true"
    providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="s"><BaseUnit s="1"/></Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Model events and information"/>
    <Category name="logStatusWarning" description="Messages behind fmi2Warning"/>
    <Category name="logStatusDiscard" description="Messages behind fmi2Discard"/>
    <Category name="logStatusError" description="Messages behind fmi2Error and fmi2Fatal"/>
    <Category name="logCalls" description="Every FMI function call (verbose)"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="20.0" stepSize="0.001"/>
  <ModelVariables>
    <!-- 1 -->
    <ScalarVariable name="tau_expr" valueReference="0" description="Delay (s) as an expression of t in the scenario syntax (t, pi, e, tau1, tau2, tau3, math::sin, if(c, a, b), ...), evaluated at each output time; empty: the input tau" causality="parameter" variability="fixed">
      <String start=""/>
    </ScalarVariable>
    <!-- 2 -->
    <ScalarVariable name="max_delay" valueReference="0" description="Largest delay the history keeps (ring of max_delay/h samples per channel); a larger delay is fmi2Error" causality="parameter" variability="fixed">
      <Real unit="s" min="0.0" start="1.0"/>
    </ScalarVariable>
    <!-- 3 -->
    <ScalarVariable name="mode" valueReference="1" description="exact: y(t) = u(t - tau(t)) whichever way t - tau(t) moves (a fast-growing delay replays history); causal: the delivered time never goes backwards (the newest delivered value is held)" causality="parameter" variability="fixed">
      <String start="exact"/>
    </ScalarVariable>
    <!-- 4 -->
    <ScalarVariable name="u1" valueReference="1" description="Channel 1 input: its value at the end of the coming step" causality="input" variability="continuous">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- 5 -->
    <ScalarVariable name="u2" valueReference="2" description="Channel 2 input: its value at the end of the coming step" causality="input" variability="continuous">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- 6 -->
    <ScalarVariable name="u3" valueReference="3" description="Channel 3 input: its value at the end of the coming step" causality="input" variability="continuous">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- 7 -->
    <ScalarVariable name="u4" valueReference="4" description="Channel 4 input: its value at the end of the coming step" causality="input" variability="continuous">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- 8 -->
    <ScalarVariable name="tau" valueReference="5" description="Delay at the end of the coming step, used when tau_expr is empty; must be &gt;= 0 and &lt;= max_delay" causality="input" variability="continuous">
      <Real unit="s" start="0.0"/>
    </ScalarVariable>
    <!-- 9 -->
    <ScalarVariable name="y1" valueReference="6" description="Channel 1 delayed: u1(t - tau(t))" causality="output" variability="continuous">
      <Real/>
    </ScalarVariable>
    <!-- 10 -->
    <ScalarVariable name="y2" valueReference="7" description="Channel 2 delayed: u2(t - tau(t))" causality="output" variability="continuous">
      <Real/>
    </ScalarVariable>
    <!-- 11 -->
    <ScalarVariable name="y3" valueReference="8" description="Channel 3 delayed: u3(t - tau(t))" causality="output" variability="continuous">
      <Real/>
    </ScalarVariable>
    <!-- 12 -->
    <ScalarVariable name="y4" valueReference="9" description="Channel 4 delayed: u4(t - tau(t))" causality="output" variability="continuous">
      <Real/>
    </ScalarVariable>
    <!-- 13 -->
    <ScalarVariable name="tau_used" valueReference="10" description="The delay applied to the current outputs" causality="output" variability="continuous">
      <Real unit="s"/>
    </ScalarVariable>
    <!-- 14 -->
    <ScalarVariable name="age" valueReference="11" description="Age of the delivered data: tau_used in mode exact (until the start is reached), more while mode causal holds a value" causality="output" variability="continuous">
      <Real unit="s"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="9" dependencies="4 8"/>
      <Unknown index="10" dependencies="5 8"/>
      <Unknown index="11" dependencies="6 8"/>
      <Unknown index="12" dependencies="7 8"/>
      <Unknown index="13" dependencies="8"/>
      <Unknown index="14" dependencies="8"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="9"/>
      <Unknown index="10"/>
      <Unknown index="11"/>
      <Unknown index="12"/>
      <Unknown index="13"/>
      <Unknown index="14"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
