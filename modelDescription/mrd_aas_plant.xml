<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="mrd_aas_plant"
  guid="{064b36ef-db5c-43fb-a781-67ff48809b68}"
  description="Quarter vehicle with an active air spring (PWM inflation/deflation valves) and an MR damper on an ISO 8608 road (plant.md of the MRD-AAS reproduction)"
  author="mrd-aas project"
  version="0.1.0"
  generationTool="fmi2-export (mrd-aas)"
  variableNamingConvention="flat"
  numberOfEventIndicators="0">
  <CoSimulation
    modelIdentifier="mrd_aas_plant"
    needsExecutionTool="false"
    canHandleVariableCommunicationStepSize="true"
    canInterpolateInputs="false"
    maxOutputDerivativeOrder="0"
    canRunAsynchronuously="false"
    canBeInstantiatedOnlyOncePerProcess="false"
    canNotUseMemoryManagementFunctions="true"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="true"
    providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="1"><BaseUnit/></Unit>
    <Unit name="1/A"><BaseUnit A="-1"/></Unit>
    <Unit name="1/m"><BaseUnit m="-1"/></Unit>
    <Unit name="1/m2"><BaseUnit m="-2"/></Unit>
    <Unit name="1/s"><BaseUnit s="-1"/></Unit>
    <Unit name="A"><BaseUnit A="1"/></Unit>
    <Unit name="J/(kg.K)"><BaseUnit m="2" s="-2" K="-1"/></Unit>
    <Unit name="K"><BaseUnit K="1"/></Unit>
    <Unit name="N"><BaseUnit kg="1" m="1" s="-2"/></Unit>
    <Unit name="N.s/(m.A)"><BaseUnit kg="1" s="-1" A="-1"/></Unit>
    <Unit name="N.s/m"><BaseUnit kg="1" s="-1"/></Unit>
    <Unit name="N/A"><BaseUnit kg="1" m="1" s="-2" A="-1"/></Unit>
    <Unit name="N/m"><BaseUnit kg="1" s="-2"/></Unit>
    <Unit name="W"><BaseUnit kg="1" m="2" s="-3"/></Unit>
    <Unit name="W/(m2.K)"><BaseUnit kg="1" s="-3" K="-1"/></Unit>
    <Unit name="bar"><BaseUnit kg="1" m="-1" s="-2" factor="100000.0"/></Unit>
    <Unit name="bar/s"><BaseUnit kg="1" m="-1" s="-3" factor="100000.0"/></Unit>
    <Unit name="kg"><BaseUnit kg="1"/></Unit>
    <Unit name="kg/s"><BaseUnit kg="1" s="-1"/></Unit>
    <Unit name="km/h"><BaseUnit m="1" s="-1" factor="0.2777777777777778"/></Unit>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
    <Unit name="m2"><BaseUnit m="2"/></Unit>
    <Unit name="m3"><BaseUnit m="3"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
    <Unit name="s/(m.A)"><BaseUnit m="-1" s="1" A="-1"/></Unit>
    <Unit name="s/m"><BaseUnit m="-1" s="1"/></Unit>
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
    <ScalarVariable name="A_as" valueReference="0" description="Effective area of the air spring (Table 2)" causality="parameter" variability="fixed">
      <Real unit="m2" min="0.0001" max="1.0" start="0.0072"/>
    </ScalarVariable>
    <!-- 2 -->
    <ScalarVariable name="h0" valueReference="1" description="Spring height at the design position (Table 2 z0, meaning assumed): V = A_as (h0 + delta)" causality="parameter" variability="fixed">
      <Real unit="m" min="0.01" max="2.0" start="0.2047"/>
    </ScalarVariable>
    <!-- 3 -->
    <ScalarVariable name="h_min_spring" valueReference="2" description="Minimum spring height (bump stop): a step that takes h0 + delta below it fails with fmi2Error" causality="parameter" variability="fixed">
      <Real unit="m" min="0.001" max="1.0" start="0.02"/>
    </ScalarVariable>
    <!-- 4 -->
    <ScalarVariable name="h_heat" valueReference="3" description="Heat transfer coefficient to the ambient (Table 2 A_heat)" causality="parameter" variability="fixed">
      <Real unit="W/(m2.K)" min="0.0" max="100000.0" start="500.0"/>
    </ScalarVariable>
    <!-- 5 -->
    <ScalarVariable name="A_heat_surf" valueReference="4" description="Heat exchange surface (assumed equal to A_as)" causality="parameter" variability="fixed">
      <Real unit="m2" min="0.0" max="10.0" start="0.0072"/>
    </ScalarVariable>
    <!-- 6 -->
    <ScalarVariable name="gamma" valueReference="5" description="Ratio of specific heats of air" causality="parameter" variability="fixed">
      <Real unit="1" min="1.05" max="1.67" start="1.4"/>
    </ScalarVariable>
    <!-- 7 -->
    <ScalarVariable name="R" valueReference="6" description="Specific gas constant of air" causality="parameter" variability="fixed">
      <Real unit="J/(kg.K)" min="50.0" max="5000.0" start="287.1"/>
    </ScalarVariable>
    <!-- 8 -->
    <ScalarVariable name="g" valueReference="7" description="Gravity" causality="parameter" variability="fixed">
      <Real unit="m/s2" min="0.1" max="100.0" start="9.807"/>
    </ScalarVariable>
    <!-- 9 -->
    <ScalarVariable name="p_atm" valueReference="8" description="Atmospheric pressure (absolute)" causality="parameter" variability="fixed">
      <Real unit="bar" min="0.1" max="2.0" start="1.0133"/>
    </ScalarVariable>
    <!-- 10 -->
    <ScalarVariable name="p0" valueReference="9" description="Initial spring pressure (absolute), used when init_mode = given_pressure" causality="parameter" variability="fixed">
      <Real unit="bar" min="0.1" max="100.0" start="5.4"/>
    </ScalarVariable>
    <!-- 11 -->
    <ScalarVariable name="init_mode" valueReference="0" description="Initial air mass: static_equilibrium (pressure from the force balance at the initial m_s, body at rest) or given_pressure (p0)" causality="parameter" variability="fixed">
      <String start="static_equilibrium"/>
    </ScalarVariable>
    <!-- 12 -->
    <ScalarVariable name="T_amb" valueReference="10" description="Ambient temperature, also the initial air temperature" causality="parameter" variability="fixed">
      <Real unit="K" min="100.0" max="600.0" start="293.15"/>
    </ScalarVariable>
    <!-- 13 -->
    <ScalarVariable name="P_r" valueReference="11" description="Reservoir (supply) pressure, absolute (assumed)" causality="parameter" variability="fixed">
      <Real unit="bar" min="0.1" max="100.0" start="16.0"/>
    </ScalarVariable>
    <!-- 14 -->
    <ScalarVariable name="T_s" valueReference="12" description="Supply air temperature (assumed)" causality="parameter" variability="fixed">
      <Real unit="K" min="100.0" max="600.0" start="293.15"/>
    </ScalarVariable>
    <!-- 15 -->
    <ScalarVariable name="C_q" valueReference="13" description="Discharge coefficient of both valves (Table 2)" causality="parameter" variability="fixed">
      <Real unit="1" min="0.0" max="1.0" start="0.08"/>
    </ScalarVariable>
    <!-- 16 -->
    <ScalarVariable name="S_x" valueReference="14" description="Orifice area of both valves (Table 2)" causality="parameter" variability="fixed">
      <Real unit="m2" min="0.0" max="0.01" start="1e-5"/>
    </ScalarVariable>
    <!-- 17 -->
    <ScalarVariable name="r_lam" valueReference="15" description="Pressure ratio above which the unchoked flow law is replaced by a linear blend to 0 at r = 1" causality="parameter" variability="fixed">
      <Real unit="1" min="0.5" max="0.9999" start="0.999"/>
    </ScalarVariable>
    <!-- 18 -->
    <ScalarVariable name="valve_mode" valueReference="1" description="Valve model: averaged (flow = duty x open flow) or switching (open for duty x T_pwm at the start of each PWM period; the solver lands on the edges)" causality="parameter" variability="fixed">
      <String start="averaged"/>
    </ScalarVariable>
    <!-- 19 -->
    <ScalarVariable name="T_pwm" valueReference="16" description="PWM period of the switching valves (assumed)" causality="parameter" variability="fixed">
      <Real unit="s" min="0.0001" max="10.0" start="0.02"/>
    </ScalarVariable>
    <!-- 20 -->
    <ScalarVariable name="m_u" valueReference="17" description="Unsprung mass (Table 2)" causality="parameter" variability="fixed">
      <Real unit="kg" min="1.0" max="1000.0" start="30.0"/>
    </ScalarVariable>
    <!-- 21 -->
    <ScalarVariable name="m_s_design" valueReference="18" description="Design sprung mass: the static tire load is (m_s_design + m_u) g and z_s = 0 at it (assumed)" causality="parameter" variability="fixed">
      <Real unit="kg" min="1.0" max="5000.0" start="300.0"/>
    </ScalarVariable>
    <!-- 22 -->
    <ScalarVariable name="k_t" valueReference="19" description="Tire radial stiffness (assumed)" causality="parameter" variability="fixed">
      <Real unit="N/m" min="1000.0" max="100000000.0" start="200000.0"/>
    </ScalarVariable>
    <!-- 23 -->
    <ScalarVariable name="c_t" valueReference="20" description="Tire radial damping (assumed)" causality="parameter" variability="fixed">
      <Real unit="N.s/m" min="0.0" max="100000.0" start="100.0"/>
    </ScalarVariable>
    <!-- 24 -->
    <ScalarVariable name="damper_model" valueReference="2" description="MR damper model: tanh (the paper&apos;s eq. 3-4 with the commanded current), smooth_hysteretic (default true damper: saturation, accumulator, seal friction, coil lag) or bouc_wen (h_int capped at 5e-5 s)" causality="parameter" variability="fixed">
      <String start="smooth_hysteretic"/>
    </ScalarVariable>
    <!-- 25 -->
    <ScalarVariable name="f1" valueReference="21" description="Damper yield force per ampere (Table 2)" causality="parameter" variability="fixed">
      <Real unit="N/A" min="0.0" max="100000.0" start="160.88"/>
    </ScalarVariable>
    <!-- 26 -->
    <ScalarVariable name="f2" valueReference="22" description="Damper yield force at 0 A (Table 2)" causality="parameter" variability="fixed">
      <Real unit="N" min="0.0" max="100000.0" start="32.8981"/>
    </ScalarVariable>
    <!-- 27 -->
    <ScalarVariable name="a1" valueReference="23" description="tanh velocity gain per ampere (Table 2)" causality="parameter" variability="fixed">
      <Real unit="s/(m.A)" min="0.0" max="100000.0" start="1.8506"/>
    </ScalarVariable>
    <!-- 28 -->
    <ScalarVariable name="a2" valueReference="24" description="tanh velocity gain at 0 A (Table 2)" causality="parameter" variability="fixed">
      <Real unit="s/m" min="0.0" max="100000.0" start="100.48"/>
    </ScalarVariable>
    <!-- 29 -->
    <ScalarVariable name="b1" valueReference="25" description="tanh displacement gain per ampere (Table 2)" causality="parameter" variability="fixed">
      <Real unit="1/A" min="0.0" max="1000.0" start="0.0819"/>
    </ScalarVariable>
    <!-- 30 -->
    <ScalarVariable name="b2" valueReference="26" description="tanh displacement gain at 0 A (Table 2)" causality="parameter" variability="fixed">
      <Real unit="1" min="0.0" max="1000.0" start="0.5245"/>
    </ScalarVariable>
    <!-- 31 -->
    <ScalarVariable name="c1" valueReference="27" description="Viscous coefficient per ampere (Table 2)" causality="parameter" variability="fixed">
      <Real unit="N.s/(m.A)" min="0.0" max="1000000.0" start="651.23"/>
    </ScalarVariable>
    <!-- 32 -->
    <ScalarVariable name="c2" valueReference="28" description="Viscous coefficient at 0 A (Table 2)" causality="parameter" variability="fixed">
      <Real unit="N.s/m" min="0.0" max="1000000.0" start="438.3"/>
    </ScalarVariable>
    <!-- 33 -->
    <ScalarVariable name="I_sat" valueReference="29" description="Saturation current of the magnetic circuit (smooth_hysteretic)" causality="parameter" variability="fixed">
      <Real unit="A" min="0.01" max="100.0" start="2.5"/>
    </ScalarVariable>
    <!-- 34 -->
    <ScalarVariable name="r_alpha" valueReference="30" description="Velocity-gain ratio of the smooth model" causality="parameter" variability="fixed">
      <Real unit="1" min="0.001" max="1000.0" start="0.8"/>
    </ScalarVariable>
    <!-- 35 -->
    <ScalarVariable name="x_w" valueReference="31" description="Width of the smooth displacement transition (replaces sign(delta))" causality="parameter" variability="fixed">
      <Real unit="m" min="1e-6" max="0.1" start="0.002"/>
    </ScalarVariable>
    <!-- 36 -->
    <ScalarVariable name="k_acc" valueReference="32" description="Gas accumulator stiffness of the damper" causality="parameter" variability="fixed">
      <Real unit="N/m" min="0.0" max="1000000.0" start="1000.0"/>
    </ScalarVariable>
    <!-- 37 -->
    <ScalarVariable name="F_f" valueReference="33" description="Seal friction force" causality="parameter" variability="fixed">
      <Real unit="N" min="0.0" max="10000.0" start="5.0"/>
    </ScalarVariable>
    <!-- 38 -->
    <ScalarVariable name="x_f" valueReference="34" description="Seal friction pre-sliding displacement" causality="parameter" variability="fixed">
      <Real unit="m" min="1e-7" max="0.1" start="0.0002"/>
    </ScalarVariable>
    <!-- 39 -->
    <ScalarVariable name="eta_c" valueReference="35" description="Coil lag rate of the effective current" causality="parameter" variability="fixed">
      <Real unit="1/s" min="0.1" max="100000.0" start="190.0"/>
    </ScalarVariable>
    <!-- 40 -->
    <ScalarVariable name="A_bw" valueReference="36" description="Bouc-Wen A" causality="parameter" variability="fixed">
      <Real unit="1" min="0.001" max="1000000.0" start="100.0"/>
    </ScalarVariable>
    <!-- 41 -->
    <ScalarVariable name="z_max" valueReference="37" description="Bouc-Wen saturation displacement" causality="parameter" variability="fixed">
      <Real unit="m" min="1e-6" max="0.1" start="0.0025"/>
    </ScalarVariable>
    <!-- 42 -->
    <ScalarVariable name="beta_bw" valueReference="38" description="Bouc-Wen beta" causality="parameter" variability="fixed">
      <Real unit="1/m2" min="0.001" max="1000000000000.0" start="8000000.0"/>
    </ScalarVariable>
    <!-- 43 -->
    <ScalarVariable name="gamma_bw" valueReference="39" description="Bouc-Wen gamma" causality="parameter" variability="fixed">
      <Real unit="1/m2" min="0.001" max="1000000000000.0" start="8000000.0"/>
    </ScalarVariable>
    <!-- 44 -->
    <ScalarVariable name="road_class" valueReference="3" description="ISO 8608 road class: flat, A, B, C, D, E, F, G or H (harmonic superposition, profile 0 at the start)" causality="parameter" variability="fixed">
      <String start="B"/>
    </ScalarVariable>
    <!-- 45 -->
    <ScalarVariable name="road_seed" valueReference="0" description="Seed of the SplitMix64 phase generator of the road" causality="parameter" variability="fixed">
      <Integer min="0" max="2147483647" start="1"/>
    </ScalarVariable>
    <!-- 46 -->
    <ScalarVariable name="N_road" valueReference="1" description="Number of spatial frequencies of the road (both ends of [n_min, n_max] included)" causality="parameter" variability="fixed">
      <Integer min="2" max="10000" start="200"/>
    </ScalarVariable>
    <!-- 47 -->
    <ScalarVariable name="n_min" valueReference="40" description="Lowest spatial frequency of the road (cycles/m)" causality="parameter" variability="fixed">
      <Real unit="1/m" min="0.001" max="100.0" start="0.011"/>
    </ScalarVariable>
    <!-- 48 -->
    <ScalarVariable name="n_max" valueReference="41" description="Highest spatial frequency of the road (cycles/m)" causality="parameter" variability="fixed">
      <Real unit="1/m" min="0.001" max="100.0" start="2.83"/>
    </ScalarVariable>
    <!-- 49 -->
    <ScalarVariable name="n0" valueReference="42" description="Reference spatial frequency of ISO 8608 (cycles/m)" causality="parameter" variability="fixed">
      <Real unit="1/m" min="0.001" max="100.0" start="0.1"/>
    </ScalarVariable>
    <!-- 50 -->
    <ScalarVariable name="road_knot_spacing" valueReference="43" description="Knot spacing of the precomputed road table (cubic Hermite between knots)" causality="parameter" variability="fixed">
      <Real unit="m" min="0.0001" max="0.1" start="0.005"/>
    </ScalarVariable>
    <!-- 51 -->
    <ScalarVariable name="v" valueReference="44" description="Vehicle speed: travelled distance x = v (t - t_start)" causality="parameter" variability="fixed">
      <Real unit="km/h" min="0.0" max="300.0" start="40.0"/>
    </ScalarVariable>
    <!-- 52 -->
    <ScalarVariable name="h_int" valueReference="45" description="RK4 internal step; each fmi2DoStep takes ceil(h/h_int) equal substeps (capped at 5e-5 s for bouc_wen)" causality="parameter" variability="fixed">
      <Real unit="s" min="1e-7" max="0.01" start="0.0001"/>
    </ScalarVariable>
    <!-- 53 -->
    <ScalarVariable name="h_int_effective" valueReference="46" description="RK4 internal step actually used (h_int, capped for bouc_wen)" causality="calculatedParameter" variability="fixed">
      <Real unit="s"/>
    </ScalarVariable>
    <!-- 54 -->
    <ScalarVariable name="m_s" valueReference="47" description="Sprung mass, e.g. the payload stages" causality="input" variability="continuous">
      <Real unit="kg" min="1.0" max="5000.0" start="300.0"/>
    </ScalarVariable>
    <!-- 55 -->
    <ScalarVariable name="duty_inflate" valueReference="48" description="PWM duty of the inflation valve; a value outside [min, max] is clamped to it with a warning" causality="input" variability="continuous">
      <Real unit="1" min="0.0" max="1.0" start="0.0"/>
    </ScalarVariable>
    <!-- 56 -->
    <ScalarVariable name="duty_deflate" valueReference="49" description="PWM duty of the deflation valve; a value outside [min, max] is clamped to it with a warning" causality="input" variability="continuous">
      <Real unit="1" min="0.0" max="1.0" start="0.0"/>
    </ScalarVariable>
    <!-- 57 -->
    <ScalarVariable name="damper_current" valueReference="50" description="Commanded MR damper coil current; below min (negative) it is clamped to min with a warning, above max refused" causality="input" variability="continuous">
      <Real unit="A" min="0.0" max="20.0" start="0.0"/>
    </ScalarVariable>
    <!-- 58 -->
    <ScalarVariable name="d_n" valueReference="51" description="Pressure disturbance added to dp/dt of the spring" causality="input" variability="continuous">
      <Real unit="bar/s" min="-1000.0" max="1000.0" start="0.0"/>
    </ScalarVariable>
    <!-- 59 -->
    <ScalarVariable name="z_r_ext" valueReference="52" description="Additive road height (bumps, a recorded profile), held over each step" causality="input" variability="continuous">
      <Real unit="m" min="-10.0" max="10.0" start="0.0"/>
    </ScalarVariable>
    <!-- 60 -->
    <ScalarVariable name="z_s" valueReference="53" description="Body displacement from the design static position (up positive)" causality="output" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 61 -->
    <ScalarVariable name="v_s" valueReference="54" description="Body velocity" causality="output" variability="continuous">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- 62 -->
    <ScalarVariable name="a_s" valueReference="55" description="Body acceleration (ride comfort), with the inputs of the last step" causality="output" variability="continuous">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <!-- 63 -->
    <ScalarVariable name="z_u" valueReference="56" description="Wheel displacement" causality="output" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 64 -->
    <ScalarVariable name="v_u" valueReference="57" description="Wheel velocity" causality="output" variability="continuous">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- 65 -->
    <ScalarVariable name="a_u" valueReference="58" description="Wheel acceleration" causality="output" variability="continuous">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <!-- 66 -->
    <ScalarVariable name="delta" valueReference="59" description="Suspension deflection z_s - z_u (extension positive): the ride-height sensor" causality="output" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 67 -->
    <ScalarVariable name="delta_dot" valueReference="60" description="Suspension deflection rate" causality="output" variability="continuous">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- 68 -->
    <ScalarVariable name="p" valueReference="61" description="Air spring pressure (absolute)" causality="output" variability="continuous">
      <Real unit="bar"/>
    </ScalarVariable>
    <!-- 69 -->
    <ScalarVariable name="T" valueReference="62" description="Air temperature in the spring" causality="output" variability="continuous">
      <Real unit="K"/>
    </ScalarVariable>
    <!-- 70 -->
    <ScalarVariable name="m_a" valueReference="63" description="Air mass in the spring" causality="output" variability="continuous">
      <Real unit="kg"/>
    </ScalarVariable>
    <!-- 71 -->
    <ScalarVariable name="V" valueReference="64" description="Air spring volume" causality="output" variability="continuous">
      <Real unit="m3"/>
    </ScalarVariable>
    <!-- 72 -->
    <ScalarVariable name="spring_height" valueReference="65" description="Air spring height h0 + delta" causality="output" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 73 -->
    <ScalarVariable name="F_as" valueReference="66" description="Air spring force A_as (p - p_atm)" causality="output" variability="continuous">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 74 -->
    <ScalarVariable name="F_d" valueReference="67" description="MR damper force of the plant&apos;s damper model (positive resists extension)" causality="output" variability="continuous">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 75 -->
    <ScalarVariable name="F_tire" valueReference="68" description="Tire force (&gt;= 0: the tire cannot pull)" causality="output" variability="continuous">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 76 -->
    <ScalarVariable name="z_r" valueReference="69" description="Road height under the wheel (profile + z_r_ext)" causality="output" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 77 -->
    <ScalarVariable name="zr_dot" valueReference="70" description="Road height rate under the wheel" causality="output" variability="continuous">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- 78 -->
    <ScalarVariable name="mdot_in" valueReference="71" description="Mass flow through the inflation valve" causality="output" variability="continuous">
      <Real unit="kg/s"/>
    </ScalarVariable>
    <!-- 79 -->
    <ScalarVariable name="mdot_out" valueReference="72" description="Mass flow through the deflation valve" causality="output" variability="continuous">
      <Real unit="kg/s"/>
    </ScalarVariable>
    <!-- 80 -->
    <ScalarVariable name="mdot_dist" valueReference="73" description="Equivalent mass flow of the pressure disturbance d_n" causality="output" variability="continuous">
      <Real unit="kg/s"/>
    </ScalarVariable>
    <!-- 81 -->
    <ScalarVariable name="Qdot" valueReference="74" description="Heat flow from the ambient into the air" causality="output" variability="continuous">
      <Real unit="W"/>
    </ScalarVariable>
    <!-- 82 -->
    <ScalarVariable name="F_d_tanh" valueReference="75" description="The paper&apos;s tanh damper model at the current state and commanded current (the controller&apos;s nominal model)" causality="output" variability="continuous">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 83 -->
    <ScalarVariable name="F_d_error" valueReference="76" description="Damper modelling error F_d - F_d_tanh (what the controller&apos;s network learns)" causality="output" variability="continuous">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 84 -->
    <ScalarVariable name="lift_off_time" valueReference="77" description="Total time with the wheel off the road" causality="output" variability="continuous">
      <Real unit="s"/>
    </ScalarVariable>
    <!-- 85 -->
    <ScalarVariable name="zeta" valueReference="78" description="Damper hysteresis state (seal friction zeta_f, or Bouc-Wen zeta in m)" causality="output" variability="continuous">
      <Real unit="1"/>
    </ScalarVariable>
    <!-- 86 -->
    <ScalarVariable name="i_eff" valueReference="79" description="Effective damper coil current (first-order lag of damper_current)" causality="output" variability="continuous">
      <Real unit="A"/>
    </ScalarVariable>
    <!-- 87 -->
    <ScalarVariable name="air_inflated" valueReference="80" description="Total air mass inflated since the start (air use)" causality="output" variability="continuous">
      <Real unit="kg"/>
    </ScalarVariable>
    <!-- 88 -->
    <ScalarVariable name="air_deflated" valueReference="81" description="Total air mass deflated since the start (air use)" causality="output" variability="continuous">
      <Real unit="kg"/>
    </ScalarVariable>
    <!-- 89 -->
    <ScalarVariable name="distance" valueReference="82" description="Travelled distance since the start" causality="output" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 90 -->
    <ScalarVariable name="solver" valueReference="4" description="Integrator of each fmi2DoStep: rk4 (ceil(h/h_int) equal substeps, the default) or dopri5 (embedded Dormand-Prince 5(4) with error control by rtol and atol; PWM edges, road knots and communication points are step boundaries)" causality="parameter" variability="fixed">
      <String start="rk4"/>
    </ScalarVariable>
    <!-- 91 -->
    <ScalarVariable name="rtol" valueReference="83" description="dopri5 relative tolerance (unused by rk4)" causality="parameter" variability="fixed">
      <Real unit="1" min="1e-10" max="0.01" start="1e-6"/>
    </ScalarVariable>
    <!-- 92 -->
    <ScalarVariable name="atol" valueReference="84" description="dopri5 absolute tolerance, in each state&apos;s unit (unused by rk4)" causality="parameter" variability="fixed">
      <Real unit="1" min="1e-14" max="0.001" start="1e-9"/>
    </ScalarVariable>
    <!-- 93 -->
    <ScalarVariable name="road_synthesis" valueReference="5" description="How the road table&apos;s knots are summed: exact (every cosine by libm, the default) or rotation (each harmonic rotated from knot to knot by a fixed angle, re-anchored by libm every 256 knots: the same profile within round-off, about 1e-15 m on class B, but other bits; about 20 times cheaper to build)" causality="parameter" variability="fixed">
      <String start="exact"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="60" dependencies=""/>
      <Unknown index="61" dependencies=""/>
      <Unknown index="62" dependencies=""/>
      <Unknown index="63" dependencies=""/>
      <Unknown index="64" dependencies=""/>
      <Unknown index="65" dependencies=""/>
      <Unknown index="66" dependencies=""/>
      <Unknown index="67" dependencies=""/>
      <Unknown index="68" dependencies=""/>
      <Unknown index="69" dependencies=""/>
      <Unknown index="70" dependencies=""/>
      <Unknown index="71" dependencies=""/>
      <Unknown index="72" dependencies=""/>
      <Unknown index="73" dependencies=""/>
      <Unknown index="74" dependencies=""/>
      <Unknown index="75" dependencies=""/>
      <Unknown index="76" dependencies=""/>
      <Unknown index="77" dependencies=""/>
      <Unknown index="78" dependencies=""/>
      <Unknown index="79" dependencies=""/>
      <Unknown index="80" dependencies=""/>
      <Unknown index="81" dependencies=""/>
      <Unknown index="82" dependencies=""/>
      <Unknown index="83" dependencies=""/>
      <Unknown index="84" dependencies=""/>
      <Unknown index="85" dependencies=""/>
      <Unknown index="86" dependencies=""/>
      <Unknown index="87" dependencies=""/>
      <Unknown index="88" dependencies=""/>
      <Unknown index="89" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="53"/>
      <Unknown index="60"/>
      <Unknown index="61"/>
      <Unknown index="62"/>
      <Unknown index="63"/>
      <Unknown index="64"/>
      <Unknown index="65"/>
      <Unknown index="66"/>
      <Unknown index="67"/>
      <Unknown index="68"/>
      <Unknown index="69"/>
      <Unknown index="70"/>
      <Unknown index="71"/>
      <Unknown index="72"/>
      <Unknown index="73"/>
      <Unknown index="74"/>
      <Unknown index="75"/>
      <Unknown index="76"/>
      <Unknown index="77"/>
      <Unknown index="78"/>
      <Unknown index="79"/>
      <Unknown index="80"/>
      <Unknown index="81"/>
      <Unknown index="82"/>
      <Unknown index="83"/>
      <Unknown index="84"/>
      <Unknown index="85"/>
      <Unknown index="86"/>
      <Unknown index="87"/>
      <Unknown index="88"/>
      <Unknown index="89"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
