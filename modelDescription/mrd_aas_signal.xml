<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="mrd_aas_signal"
  guid="{5b0f3c8e-2a51-4c7e-9d35-7f1e6a4c2b90}"
  description="Four Real signals of time, y1..y4, each given by a String parameter signal1..signal4: an expression of t in the mrd-aas scenario syntax (t, pi, e, tau1..tau3, math::sin, if(c, a, b), a constant) or a table &apos;linear: t v; t v; ...&apos; / &apos;step: t v; ...&apos;. After fmi2DoStep number n the outputs are the signals at t0 + n*h; in initialization mode at the start time. The same tables and expressions as the mrd-aas master&apos;s signals."
  author="mrd-aas project"
  version="0.1.0"
  generationTool="fmi2-export (mrd-aas)"
  variableNamingConvention="flat"
  numberOfEventIndicators="0">
  <CoSimulation
    modelIdentifier="mrd_aas_signal"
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
    <ScalarVariable name="signal1" valueReference="0" description="Output y1 as a function of t: an expression of t (scenario syntax), or a table &apos;linear: t v; t v; ...&apos; or &apos;step: t v; ...&apos;" causality="parameter" variability="fixed">
      <String start="0.0"/>
    </ScalarVariable>
    <!-- 2 -->
    <ScalarVariable name="signal2" valueReference="1" description="Output y2 as a function of t (the syntax of signal1)" causality="parameter" variability="fixed">
      <String start="0.0"/>
    </ScalarVariable>
    <!-- 3 -->
    <ScalarVariable name="signal3" valueReference="2" description="Output y3 as a function of t (the syntax of signal1)" causality="parameter" variability="fixed">
      <String start="0.0"/>
    </ScalarVariable>
    <!-- 4 -->
    <ScalarVariable name="signal4" valueReference="3" description="Output y4 as a function of t (the syntax of signal1)" causality="parameter" variability="fixed">
      <String start="0.0"/>
    </ScalarVariable>
    <!-- 5 -->
    <ScalarVariable name="y1" valueReference="0" description="signal1 at the current communication point" causality="output" variability="continuous">
      <Real/>
    </ScalarVariable>
    <!-- 6 -->
    <ScalarVariable name="y2" valueReference="1" description="signal2 at the current communication point" causality="output" variability="continuous">
      <Real/>
    </ScalarVariable>
    <!-- 7 -->
    <ScalarVariable name="y3" valueReference="2" description="signal3 at the current communication point" causality="output" variability="continuous">
      <Real/>
    </ScalarVariable>
    <!-- 8 -->
    <ScalarVariable name="y4" valueReference="3" description="signal4 at the current communication point" causality="output" variability="continuous">
      <Real/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="5" dependencies=""/>
      <Unknown index="6" dependencies=""/>
      <Unknown index="7" dependencies=""/>
      <Unknown index="8" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="5"/>
      <Unknown index="6"/>
      <Unknown index="7"/>
      <Unknown index="8"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
