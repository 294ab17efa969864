<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="HybridLqrController" guid="{f8e09436-ca03-7d9e-e919-961943eea827}" description="Cartesian hybrid LQR (Vatankhahghadim &amp; Damaren 2017): specific-charge command (Lorentz force) and impulsive thrusts tracking a circular or elliptic PCO" generationTool="lorentz_formation 0.1.0" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="HybridLqrController" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" canNotUseMemoryManagementFunctions="true"/>
  <UnitDefinitions>
    <Unit name="1"/>
    <Unit name="C/kg"><BaseUnit kg="-1" s="1" A="1"/></Unit>
    <Unit name="T"><BaseUnit kg="1" s="-2" A="-1"/></Unit>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="m3/s2"><BaseUnit m="3" s="-2"/></Unit>
    <Unit name="rad"><BaseUnit rad="1"/></Unit>
    <Unit name="rad/s"><BaseUnit rad="1" s="-1"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Initialization, impulses and other events"/>
    <Category name="logStatusWarning" description="Messages with status fmi2Warning"/>
    <Category name="logStatusDiscard" description="Messages with status fmi2Discard"/>
    <Category name="logStatusError" description="Messages with status fmi2Error"/>
    <Category name="logStatusFatal" description="Messages with status fmi2Fatal"/>
    <Category name="logAll" description="All messages"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="59438.0" stepSize="0.1"/>
  <ModelVariables>
    <ScalarVariable name="chief_a" valueReference="0" description="Chief nominal initial semimajor axis (B_ct orbit, Sec. 4.1)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="7092000.0"/>
    </ScalarVariable>
    <ScalarVariable name="chief_e" valueReference="1" description="Chief nominal eccentricity (0 &lt;= e &lt; 1; the circular reference uses e = 0 in its model)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" min="0.0" max="1.0" start="0.1"/>
    </ScalarVariable>
    <ScalarVariable name="chief_i" valueReference="2" description="Chief nominal inclination" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" min="0.0" max="3.141592653589793" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="chief_raan" valueReference="3" description="Chief nominal right ascension of the ascending node" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" start="0.7853981633974483"/>
    </ScalarVariable>
    <ScalarVariable name="chief_argp" valueReference="4" description="Chief nominal argument of perigee" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" start="0.7853981633974483"/>
    </ScalarVariable>
    <ScalarVariable name="chief_M0" valueReference="5" description="Chief nominal mean anomaly at t = 0 (0: t0 = 0 is the perigee passage)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="mu" valueReference="6" description="Earth gravitational parameter" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m3/s2" start="398600000000000.0"/>
    </ScalarVariable>
    <ScalarVariable name="omega_E" valueReference="7" description="Earth rotation rate" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s" start="7.2921159e-5"/>
    </ScalarVariable>
    <ScalarVariable name="B0" valueReference="8" description="Dipole field strength on the reference sphere (default DGRF 1975)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="T" start="3.0696e-5"/>
    </ScalarVariable>
    <ScalarVariable name="R_B" valueReference="9" description="Reference radius of the dipole field" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="6371200.0"/>
    </ScalarVariable>
    <ScalarVariable name="dipole_coelevation" valueReference="10" description="Coelevation of the (southern-pointing) dipole axis, Earth-fixed" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" start="2.9443704481144337"/>
    </ScalarVariable>
    <ScalarVariable name="dipole_longitude" valueReference="11" description="East longitude of the dipole axis, Earth-fixed" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" start="1.911135530933791"/>
    </ScalarVariable>
    <ScalarVariable name="greenwich_angle0" valueReference="12" description="Greenwich sidereal angle at t = 0" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="reference" valueReference="13" description="Reference orbit: 0 = circular PCO (eq. 12-13, HCW model with e = 0), 1 = elliptic PCO (eq. 14-16)" causality="parameter" variability="fixed" initial="exact">
      <Integer min="0" max="1" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="eq16_reading" valueReference="14" description="Eq. 16 reading: 0 = l, e osculating from the measured chief state; 1 = l, e of the nominal elements" causality="parameter" variability="fixed" initial="exact">
      <Integer min="0" max="1" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="R_pco" valueReference="15" description="Radius of the projected circular orbit" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="2000.0"/>
    </ScalarVariable>
    <ScalarVariable name="alpha0" valueReference="16" description="Initial phase of the circular PCO (eq. 12)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" start="1.5707963267948966"/>
    </ScalarVariable>
    <ScalarVariable name="impulses_per_orbit" valueReference="17" description="Impulses per orbit, equally spaced (0 = Lorentz only)" causality="parameter" variability="fixed" initial="exact">
      <Integer min="0" max="1000" start="4"/>
    </ScalarVariable>
    <ScalarVariable name="first_impulse" valueReference="18" description="Time of the first impulse" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="horizon_orbits" valueReference="19" description="Horizon t_f of the hybrid cost, in nominal orbital periods" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="10.0"/>
    </ScalarVariable>
    <ScalarVariable name="S_pos" valueReference="20" description="Terminal weight S, position block (S = blockdiag(S_pos 1, S_vel 1), eq. 18)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="1000000.0"/>
    </ScalarVariable>
    <ScalarVariable name="S_vel" valueReference="21" description="Terminal weight S, velocity block" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="1000000.0"/>
    </ScalarVariable>
    <ScalarVariable name="Q_ct_pos" valueReference="22" description="Continuous state weight Q_ct, position block" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="100.0"/>
    </ScalarVariable>
    <ScalarVariable name="Q_ct_vel" valueReference="23" description="Continuous state weight Q_ct, velocity block" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="100000.0"/>
    </ScalarVariable>
    <ScalarVariable name="R_ct" valueReference="24" description="Continuous input weight R_ct (specific charge)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="10000000000.0"/>
    </ScalarVariable>
    <ScalarVariable name="Q_ds_pos" valueReference="25" description="Impulse state weight Q_ds, position block" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="100.0"/>
    </ScalarVariable>
    <ScalarVariable name="Q_ds_vel" valueReference="26" description="Impulse state weight Q_ds, velocity block" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="100000.0"/>
    </ScalarVariable>
    <ScalarVariable name="R_ds" valueReference="27" description="Impulse input weight R_ds = R_ds 1" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="10000000000.0"/>
    </ScalarVariable>
    <ScalarVariable name="gramian_weights" valueReference="28" description="Use the Gramian weights of Sec. 4.4 (Q_ct = gramian_Q_ct Xi_nz Xi_nz^T, Q_ds = gramian_Q_ds Xi_z Xi_z^T) instead of the blocks" causality="parameter" variability="fixed" initial="exact">
      <Boolean start="false"/>
    </ScalarVariable>
    <ScalarVariable name="gramian_Q_ct" valueReference="29" description="Scale of Q_ct with Gramian weights" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="100000.0"/>
    </ScalarVariable>
    <ScalarVariable name="gramian_Q_ds" valueReference="30" description="Scale of Q_ds with Gramian weights" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="400000000000.0"/>
    </ScalarVariable>
    <ScalarVariable name="gramian_orbits" valueReference="31" description="Interval of the controllability Gramian in orbits (0: the horizon)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="riccati_step" valueReference="32" description="RK4 step of the backward Riccati pass (eq. 19a)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="riccati_store_every" valueReference="33" description="P(t) is stored every this many Riccati steps (Hermite interpolation between)" causality="parameter" variability="fixed" initial="exact">
      <Integer min="1" start="10"/>
    </ScalarVariable>
    <ScalarVariable name="rho_x" valueReference="34" description="Measured deputy position relative to the chief, Hill frame, x component" causality="input" variability="continuous">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="rho_y" valueReference="35" description="Measured deputy position relative to the chief, Hill frame, y component" causality="input" variability="continuous">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="rho_z" valueReference="36" description="Measured deputy position relative to the chief, Hill frame, z component" causality="input" variability="continuous">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="rhodot_x" valueReference="37" description="Measured deputy velocity relative to the chief, Hill frame, x component" causality="input" variability="continuous">
      <Real unit="m/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="rhodot_y" valueReference="38" description="Measured deputy velocity relative to the chief, Hill frame, y component" causality="input" variability="continuous">
      <Real unit="m/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="rhodot_z" valueReference="39" description="Measured deputy velocity relative to the chief, Hill frame, z component" causality="input" variability="continuous">
      <Real unit="m/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="r_c_x" valueReference="40" description="Measured chief position, ECI, x component" causality="input" variability="continuous">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="r_c_y" valueReference="41" description="Measured chief position, ECI, y component" causality="input" variability="continuous">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="r_c_z" valueReference="42" description="Measured chief position, ECI, z component" causality="input" variability="continuous">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="v_c_x" valueReference="43" description="Measured chief velocity, ECI, x component" causality="input" variability="continuous">
      <Real unit="m/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="v_c_y" valueReference="44" description="Measured chief velocity, ECI, y component" causality="input" variability="continuous">
      <Real unit="m/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="v_c_z" valueReference="45" description="Measured chief velocity, ECI, z component" causality="input" variability="continuous">
      <Real unit="m/s" start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="next_impulse_time" valueReference="46" description="Time of the next impulse after this point (the horizon end when none is left)" causality="output" variability="discrete" initial="calculated">
      <Real unit="s"/>
    </ScalarVariable>
    <ScalarVariable name="q_m" valueReference="47" description="Commanded specific charge (eq. 20a), with P(t+) and the post-impulse error at an impulse time" causality="output" variability="continuous" initial="calculated">
      <Real unit="C/kg"/>
    </ScalarVariable>
    <ScalarVariable name="dv_x" valueReference="48" description="Commanded impulse in the Hill frame (eq. 20b); non-zero only at the communication point of an impulse, x component" causality="output" variability="discrete" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="dv_y" valueReference="49" description="Commanded impulse in the Hill frame (eq. 20b); non-zero only at the communication point of an impulse, y component" causality="output" variability="discrete" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="dv_z" valueReference="50" description="Commanded impulse in the Hill frame (eq. 20b); non-zero only at the communication point of an impulse, z component" causality="output" variability="discrete" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="impulse_count" valueReference="51" description="Number of impulses commanded so far, including one at this point (wire to the plant's impulse_count)" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <ScalarVariable name="e_pos_x" valueReference="52" description="Tracking error rho - rho_ref (eq. 17), before any impulse at this point, x component" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="e_pos_y" valueReference="53" description="Tracking error rho - rho_ref (eq. 17), before any impulse at this point, y component" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="e_pos_z" valueReference="54" description="Tracking error rho - rho_ref (eq. 17), before any impulse at this point, z component" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="e_vel_x" valueReference="55" description="Tracking error rhodot - rhodot_ref (eq. 17), before any impulse at this point, x component" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="e_vel_y" valueReference="56" description="Tracking error rhodot - rhodot_ref (eq. 17), before any impulse at this point, y component" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="e_vel_z" valueReference="57" description="Tracking error rhodot - rhodot_ref (eq. 17), before any impulse at this point, z component" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="rho_ref_x" valueReference="58" description="Reference relative position (eq. 12 or 14), Hill frame, x component" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="rho_ref_y" valueReference="59" description="Reference relative position (eq. 12 or 14), Hill frame, y component" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="rho_ref_z" valueReference="60" description="Reference relative position (eq. 12 or 14), Hill frame, z component" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="rhodot_ref_x" valueReference="61" description="Reference relative velocity (eq. 13 or 15), Hill frame, x component" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="rhodot_ref_y" valueReference="62" description="Reference relative velocity (eq. 13 or 15), Hill frame, y component" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="rhodot_ref_z" valueReference="63" description="Reference relative velocity (eq. 13 or 15), Hill frame, z component" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="J_running" valueReference="64" description="Hybrid cost of eq. 18 accrued so far (trapezoid over communication points), without the terminal term" causality="output" variability="continuous" initial="calculated">
      <Real unit="1"/>
    </ScalarVariable>
    <ScalarVariable name="J" valueReference="65" description="J_running plus the terminal term 1/2 e^T S e at this point (equals eq. 18 at t_f)" causality="output" variability="continuous" initial="calculated">
      <Real unit="1"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="47" dependencies=""/>
      <Unknown index="48" dependencies="35 36 37 38 39 40 41 42 43 44 45 46"/>
      <Unknown index="49" dependencies="35 36 37 38 39 40 41 42 43 44 45 46"/>
      <Unknown index="50" dependencies="35 36 37 38 39 40 41 42 43 44 45 46"/>
      <Unknown index="51" dependencies="35 36 37 38 39 40 41 42 43 44 45 46"/>
      <Unknown index="52" dependencies="35 36 37 38 39 40 41 42 43 44 45 46"/>
      <Unknown index="53" dependencies="35 36 37 38 39 40 41 42 43 44 45 46"/>
      <Unknown index="54" dependencies="35 36 37 38 39 40 41 42 43 44 45 46"/>
      <Unknown index="55" dependencies="35 36 37 38 39 40 41 42 43 44 45 46"/>
      <Unknown index="56" dependencies="35 36 37 38 39 40 41 42 43 44 45 46"/>
      <Unknown index="57" dependencies="35 36 37 38 39 40 41 42 43 44 45 46"/>
      <Unknown index="58" dependencies="35 36 37 38 39 40 41 42 43 44 45 46"/>
      <Unknown index="59" dependencies="35 36 37 38 39 40 41 42 43 44 45 46"/>
      <Unknown index="60" dependencies="35 36 37 38 39 40 41 42 43 44 45 46"/>
      <Unknown index="61" dependencies="35 36 37 38 39 40 41 42 43 44 45 46"/>
      <Unknown index="62" dependencies="35 36 37 38 39 40 41 42 43 44 45 46"/>
      <Unknown index="63" dependencies="35 36 37 38 39 40 41 42 43 44 45 46"/>
      <Unknown index="64" dependencies="35 36 37 38 39 40 41 42 43 44 45 46"/>
      <Unknown index="65" dependencies="35 36 37 38 39 40 41 42 43 44 45 46"/>
      <Unknown index="66" dependencies="35 36 37 38 39 40 41 42 43 44 45 46"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="47"/>
      <Unknown index="48"/>
      <Unknown index="49"/>
      <Unknown index="50"/>
      <Unknown index="51"/>
      <Unknown index="52"/>
      <Unknown index="53"/>
      <Unknown index="54"/>
      <Unknown index="55"/>
      <Unknown index="56"/>
      <Unknown index="57"/>
      <Unknown index="58"/>
      <Unknown index="59"/>
      <Unknown index="60"/>
      <Unknown index="61"/>
      <Unknown index="62"/>
      <Unknown index="63"/>
      <Unknown index="64"/>
      <Unknown index="65"/>
      <Unknown index="66"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
