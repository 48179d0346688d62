<?xml version="1.0" encoding="UTF-8"?>
<!-- A swarm: 300 holonomic robots scattered over a 20 × 14 m field aggregate around a beacon at
     the centre, by potential fields: a pull towards it from anywhere that eases off near it,
     and a push away from its last 0.8 m, so they gather into a packed ring instead of piling
     onto one spot; the simulator's contacts keep them from overlapping.
     Run it:  easyrobots sim examples/swarm.xml
     (the README runs it with a plot, and over many seeds into a CSV)
     (Generated: a jittered 20 × 15 grid of start places, 0.9 × 0.8 m apart, seed 11.) -->
<application name="swarm" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">

  <sensor xsi:type="GlobalPositionSensor" id="vision" confidence="0.9" period="16ms" />

  <entity xsi:type="AbstractRobot" id="bot000" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot001" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot002" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot003" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot004" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot005" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot006" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot007" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot008" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot009" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot010" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot011" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot012" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot013" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot014" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot015" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot016" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot017" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot018" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot019" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot020" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot021" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot022" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot023" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot024" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot025" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot026" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot027" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot028" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot029" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot030" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot031" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot032" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot033" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot034" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot035" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot036" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot037" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot038" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot039" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot040" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot041" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot042" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot043" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot044" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot045" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot046" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot047" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot048" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot049" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot050" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot051" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot052" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot053" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot054" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot055" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot056" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot057" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot058" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot059" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot060" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot061" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot062" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot063" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot064" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot065" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot066" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot067" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot068" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot069" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot070" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot071" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot072" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot073" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot074" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot075" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot076" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot077" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot078" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot079" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot080" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot081" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot082" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot083" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot084" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot085" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot086" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot087" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot088" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot089" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot090" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot091" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot092" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot093" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot094" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot095" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot096" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot097" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot098" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot099" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot100" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot101" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot102" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot103" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot104" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot105" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot106" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot107" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot108" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot109" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot110" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot111" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot112" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot113" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot114" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot115" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot116" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot117" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot118" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot119" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot120" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot121" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot122" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot123" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot124" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot125" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot126" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot127" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot128" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot129" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot130" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot131" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot132" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot133" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot134" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot135" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot136" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot137" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot138" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot139" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot140" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot141" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot142" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot143" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot144" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot145" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot146" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot147" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot148" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot149" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot150" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot151" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot152" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot153" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot154" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot155" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot156" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot157" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot158" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot159" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot160" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot161" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot162" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot163" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot164" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot165" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot166" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot167" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot168" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot169" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot170" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot171" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot172" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot173" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot174" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot175" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot176" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot177" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot178" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot179" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot180" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot181" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot182" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot183" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot184" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot185" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot186" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot187" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot188" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot189" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot190" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot191" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot192" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot193" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot194" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot195" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot196" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot197" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot198" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot199" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot200" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot201" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot202" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot203" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot204" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot205" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot206" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot207" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot208" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot209" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot210" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot211" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot212" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot213" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot214" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot215" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot216" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot217" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot218" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot219" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot220" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot221" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot222" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot223" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot224" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot225" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot226" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot227" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot228" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot229" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot230" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot231" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot232" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot233" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot234" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot235" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot236" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot237" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot238" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot239" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot240" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot241" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot242" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot243" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot244" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot245" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot246" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot247" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot248" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot249" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot250" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot251" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot252" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot253" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot254" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot255" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot256" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot257" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot258" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot259" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot260" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot261" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot262" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot263" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot264" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot265" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot266" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot267" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot268" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot269" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot270" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot271" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot272" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot273" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot274" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot275" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot276" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot277" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot278" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot279" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot280" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot281" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot282" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot283" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot284" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot285" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot286" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot287" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot288" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot289" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot290" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot291" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot292" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot293" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot294" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot295" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot296" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot297" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot298" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="bot299" positionId="vision" />

  <strategy xsi:type="PotentialFieldsStrategy" id="aggregate">
    <controlledRobot>bot000</controlledRobot>
    <controlledRobot>bot001</controlledRobot>
    <controlledRobot>bot002</controlledRobot>
    <controlledRobot>bot003</controlledRobot>
    <controlledRobot>bot004</controlledRobot>
    <controlledRobot>bot005</controlledRobot>
    <controlledRobot>bot006</controlledRobot>
    <controlledRobot>bot007</controlledRobot>
    <controlledRobot>bot008</controlledRobot>
    <controlledRobot>bot009</controlledRobot>
    <controlledRobot>bot010</controlledRobot>
    <controlledRobot>bot011</controlledRobot>
    <controlledRobot>bot012</controlledRobot>
    <controlledRobot>bot013</controlledRobot>
    <controlledRobot>bot014</controlledRobot>
    <controlledRobot>bot015</controlledRobot>
    <controlledRobot>bot016</controlledRobot>
    <controlledRobot>bot017</controlledRobot>
    <controlledRobot>bot018</controlledRobot>
    <controlledRobot>bot019</controlledRobot>
    <controlledRobot>bot020</controlledRobot>
    <controlledRobot>bot021</controlledRobot>
    <controlledRobot>bot022</controlledRobot>
    <controlledRobot>bot023</controlledRobot>
    <controlledRobot>bot024</controlledRobot>
    <controlledRobot>bot025</controlledRobot>
    <controlledRobot>bot026</controlledRobot>
    <controlledRobot>bot027</controlledRobot>
    <controlledRobot>bot028</controlledRobot>
    <controlledRobot>bot029</controlledRobot>
    <controlledRobot>bot030</controlledRobot>
    <controlledRobot>bot031</controlledRobot>
    <controlledRobot>bot032</controlledRobot>
    <controlledRobot>bot033</controlledRobot>
    <controlledRobot>bot034</controlledRobot>
    <controlledRobot>bot035</controlledRobot>
    <controlledRobot>bot036</controlledRobot>
    <controlledRobot>bot037</controlledRobot>
    <controlledRobot>bot038</controlledRobot>
    <controlledRobot>bot039</controlledRobot>
    <controlledRobot>bot040</controlledRobot>
    <controlledRobot>bot041</controlledRobot>
    <controlledRobot>bot042</controlledRobot>
    <controlledRobot>bot043</controlledRobot>
    <controlledRobot>bot044</controlledRobot>
    <controlledRobot>bot045</controlledRobot>
    <controlledRobot>bot046</controlledRobot>
    <controlledRobot>bot047</controlledRobot>
    <controlledRobot>bot048</controlledRobot>
    <controlledRobot>bot049</controlledRobot>
    <controlledRobot>bot050</controlledRobot>
    <controlledRobot>bot051</controlledRobot>
    <controlledRobot>bot052</controlledRobot>
    <controlledRobot>bot053</controlledRobot>
    <controlledRobot>bot054</controlledRobot>
    <controlledRobot>bot055</controlledRobot>
    <controlledRobot>bot056</controlledRobot>
    <controlledRobot>bot057</controlledRobot>
    <controlledRobot>bot058</controlledRobot>
    <controlledRobot>bot059</controlledRobot>
    <controlledRobot>bot060</controlledRobot>
    <controlledRobot>bot061</controlledRobot>
    <controlledRobot>bot062</controlledRobot>
    <controlledRobot>bot063</controlledRobot>
    <controlledRobot>bot064</controlledRobot>
    <controlledRobot>bot065</controlledRobot>
    <controlledRobot>bot066</controlledRobot>
    <controlledRobot>bot067</controlledRobot>
    <controlledRobot>bot068</controlledRobot>
    <controlledRobot>bot069</controlledRobot>
    <controlledRobot>bot070</controlledRobot>
    <controlledRobot>bot071</controlledRobot>
    <controlledRobot>bot072</controlledRobot>
    <controlledRobot>bot073</controlledRobot>
    <controlledRobot>bot074</controlledRobot>
    <controlledRobot>bot075</controlledRobot>
    <controlledRobot>bot076</controlledRobot>
    <controlledRobot>bot077</controlledRobot>
    <controlledRobot>bot078</controlledRobot>
    <controlledRobot>bot079</controlledRobot>
    <controlledRobot>bot080</controlledRobot>
    <controlledRobot>bot081</controlledRobot>
    <controlledRobot>bot082</controlledRobot>
    <controlledRobot>bot083</controlledRobot>
    <controlledRobot>bot084</controlledRobot>
    <controlledRobot>bot085</controlledRobot>
    <controlledRobot>bot086</controlledRobot>
    <controlledRobot>bot087</controlledRobot>
    <controlledRobot>bot088</controlledRobot>
    <controlledRobot>bot089</controlledRobot>
    <controlledRobot>bot090</controlledRobot>
    <controlledRobot>bot091</controlledRobot>
    <controlledRobot>bot092</controlledRobot>
    <controlledRobot>bot093</controlledRobot>
    <controlledRobot>bot094</controlledRobot>
    <controlledRobot>bot095</controlledRobot>
    <controlledRobot>bot096</controlledRobot>
    <controlledRobot>bot097</controlledRobot>
    <controlledRobot>bot098</controlledRobot>
    <controlledRobot>bot099</controlledRobot>
    <controlledRobot>bot100</controlledRobot>
    <controlledRobot>bot101</controlledRobot>
    <controlledRobot>bot102</controlledRobot>
    <controlledRobot>bot103</controlledRobot>
    <controlledRobot>bot104</controlledRobot>
    <controlledRobot>bot105</controlledRobot>
    <controlledRobot>bot106</controlledRobot>
    <controlledRobot>bot107</controlledRobot>
    <controlledRobot>bot108</controlledRobot>
    <controlledRobot>bot109</controlledRobot>
    <controlledRobot>bot110</controlledRobot>
    <controlledRobot>bot111</controlledRobot>
    <controlledRobot>bot112</controlledRobot>
    <controlledRobot>bot113</controlledRobot>
    <controlledRobot>bot114</controlledRobot>
    <controlledRobot>bot115</controlledRobot>
    <controlledRobot>bot116</controlledRobot>
    <controlledRobot>bot117</controlledRobot>
    <controlledRobot>bot118</controlledRobot>
    <controlledRobot>bot119</controlledRobot>
    <controlledRobot>bot120</controlledRobot>
    <controlledRobot>bot121</controlledRobot>
    <controlledRobot>bot122</controlledRobot>
    <controlledRobot>bot123</controlledRobot>
    <controlledRobot>bot124</controlledRobot>
    <controlledRobot>bot125</controlledRobot>
    <controlledRobot>bot126</controlledRobot>
    <controlledRobot>bot127</controlledRobot>
    <controlledRobot>bot128</controlledRobot>
    <controlledRobot>bot129</controlledRobot>
    <controlledRobot>bot130</controlledRobot>
    <controlledRobot>bot131</controlledRobot>
    <controlledRobot>bot132</controlledRobot>
    <controlledRobot>bot133</controlledRobot>
    <controlledRobot>bot134</controlledRobot>
    <controlledRobot>bot135</controlledRobot>
    <controlledRobot>bot136</controlledRobot>
    <controlledRobot>bot137</controlledRobot>
    <controlledRobot>bot138</controlledRobot>
    <controlledRobot>bot139</controlledRobot>
    <controlledRobot>bot140</controlledRobot>
    <controlledRobot>bot141</controlledRobot>
    <controlledRobot>bot142</controlledRobot>
    <controlledRobot>bot143</controlledRobot>
    <controlledRobot>bot144</controlledRobot>
    <controlledRobot>bot145</controlledRobot>
    <controlledRobot>bot146</controlledRobot>
    <controlledRobot>bot147</controlledRobot>
    <controlledRobot>bot148</controlledRobot>
    <controlledRobot>bot149</controlledRobot>
    <controlledRobot>bot150</controlledRobot>
    <controlledRobot>bot151</controlledRobot>
    <controlledRobot>bot152</controlledRobot>
    <controlledRobot>bot153</controlledRobot>
    <controlledRobot>bot154</controlledRobot>
    <controlledRobot>bot155</controlledRobot>
    <controlledRobot>bot156</controlledRobot>
    <controlledRobot>bot157</controlledRobot>
    <controlledRobot>bot158</controlledRobot>
    <controlledRobot>bot159</controlledRobot>
    <controlledRobot>bot160</controlledRobot>
    <controlledRobot>bot161</controlledRobot>
    <controlledRobot>bot162</controlledRobot>
    <controlledRobot>bot163</controlledRobot>
    <controlledRobot>bot164</controlledRobot>
    <controlledRobot>bot165</controlledRobot>
    <controlledRobot>bot166</controlledRobot>
    <controlledRobot>bot167</controlledRobot>
    <controlledRobot>bot168</controlledRobot>
    <controlledRobot>bot169</controlledRobot>
    <controlledRobot>bot170</controlledRobot>
    <controlledRobot>bot171</controlledRobot>
    <controlledRobot>bot172</controlledRobot>
    <controlledRobot>bot173</controlledRobot>
    <controlledRobot>bot174</controlledRobot>
    <controlledRobot>bot175</controlledRobot>
    <controlledRobot>bot176</controlledRobot>
    <controlledRobot>bot177</controlledRobot>
    <controlledRobot>bot178</controlledRobot>
    <controlledRobot>bot179</controlledRobot>
    <controlledRobot>bot180</controlledRobot>
    <controlledRobot>bot181</controlledRobot>
    <controlledRobot>bot182</controlledRobot>
    <controlledRobot>bot183</controlledRobot>
    <controlledRobot>bot184</controlledRobot>
    <controlledRobot>bot185</controlledRobot>
    <controlledRobot>bot186</controlledRobot>
    <controlledRobot>bot187</controlledRobot>
    <controlledRobot>bot188</controlledRobot>
    <controlledRobot>bot189</controlledRobot>
    <controlledRobot>bot190</controlledRobot>
    <controlledRobot>bot191</controlledRobot>
    <controlledRobot>bot192</controlledRobot>
    <controlledRobot>bot193</controlledRobot>
    <controlledRobot>bot194</controlledRobot>
    <controlledRobot>bot195</controlledRobot>
    <controlledRobot>bot196</controlledRobot>
    <controlledRobot>bot197</controlledRobot>
    <controlledRobot>bot198</controlledRobot>
    <controlledRobot>bot199</controlledRobot>
    <controlledRobot>bot200</controlledRobot>
    <controlledRobot>bot201</controlledRobot>
    <controlledRobot>bot202</controlledRobot>
    <controlledRobot>bot203</controlledRobot>
    <controlledRobot>bot204</controlledRobot>
    <controlledRobot>bot205</controlledRobot>
    <controlledRobot>bot206</controlledRobot>
    <controlledRobot>bot207</controlledRobot>
    <controlledRobot>bot208</controlledRobot>
    <controlledRobot>bot209</controlledRobot>
    <controlledRobot>bot210</controlledRobot>
    <controlledRobot>bot211</controlledRobot>
    <controlledRobot>bot212</controlledRobot>
    <controlledRobot>bot213</controlledRobot>
    <controlledRobot>bot214</controlledRobot>
    <controlledRobot>bot215</controlledRobot>
    <controlledRobot>bot216</controlledRobot>
    <controlledRobot>bot217</controlledRobot>
    <controlledRobot>bot218</controlledRobot>
    <controlledRobot>bot219</controlledRobot>
    <controlledRobot>bot220</controlledRobot>
    <controlledRobot>bot221</controlledRobot>
    <controlledRobot>bot222</controlledRobot>
    <controlledRobot>bot223</controlledRobot>
    <controlledRobot>bot224</controlledRobot>
    <controlledRobot>bot225</controlledRobot>
    <controlledRobot>bot226</controlledRobot>
    <controlledRobot>bot227</controlledRobot>
    <controlledRobot>bot228</controlledRobot>
    <controlledRobot>bot229</controlledRobot>
    <controlledRobot>bot230</controlledRobot>
    <controlledRobot>bot231</controlledRobot>
    <controlledRobot>bot232</controlledRobot>
    <controlledRobot>bot233</controlledRobot>
    <controlledRobot>bot234</controlledRobot>
    <controlledRobot>bot235</controlledRobot>
    <controlledRobot>bot236</controlledRobot>
    <controlledRobot>bot237</controlledRobot>
    <controlledRobot>bot238</controlledRobot>
    <controlledRobot>bot239</controlledRobot>
    <controlledRobot>bot240</controlledRobot>
    <controlledRobot>bot241</controlledRobot>
    <controlledRobot>bot242</controlledRobot>
    <controlledRobot>bot243</controlledRobot>
    <controlledRobot>bot244</controlledRobot>
    <controlledRobot>bot245</controlledRobot>
    <controlledRobot>bot246</controlledRobot>
    <controlledRobot>bot247</controlledRobot>
    <controlledRobot>bot248</controlledRobot>
    <controlledRobot>bot249</controlledRobot>
    <controlledRobot>bot250</controlledRobot>
    <controlledRobot>bot251</controlledRobot>
    <controlledRobot>bot252</controlledRobot>
    <controlledRobot>bot253</controlledRobot>
    <controlledRobot>bot254</controlledRobot>
    <controlledRobot>bot255</controlledRobot>
    <controlledRobot>bot256</controlledRobot>
    <controlledRobot>bot257</controlledRobot>
    <controlledRobot>bot258</controlledRobot>
    <controlledRobot>bot259</controlledRobot>
    <controlledRobot>bot260</controlledRobot>
    <controlledRobot>bot261</controlledRobot>
    <controlledRobot>bot262</controlledRobot>
    <controlledRobot>bot263</controlledRobot>
    <controlledRobot>bot264</controlledRobot>
    <controlledRobot>bot265</controlledRobot>
    <controlledRobot>bot266</controlledRobot>
    <controlledRobot>bot267</controlledRobot>
    <controlledRobot>bot268</controlledRobot>
    <controlledRobot>bot269</controlledRobot>
    <controlledRobot>bot270</controlledRobot>
    <controlledRobot>bot271</controlledRobot>
    <controlledRobot>bot272</controlledRobot>
    <controlledRobot>bot273</controlledRobot>
    <controlledRobot>bot274</controlledRobot>
    <controlledRobot>bot275</controlledRobot>
    <controlledRobot>bot276</controlledRobot>
    <controlledRobot>bot277</controlledRobot>
    <controlledRobot>bot278</controlledRobot>
    <controlledRobot>bot279</controlledRobot>
    <controlledRobot>bot280</controlledRobot>
    <controlledRobot>bot281</controlledRobot>
    <controlledRobot>bot282</controlledRobot>
    <controlledRobot>bot283</controlledRobot>
    <controlledRobot>bot284</controlledRobot>
    <controlledRobot>bot285</controlledRobot>
    <controlledRobot>bot286</controlledRobot>
    <controlledRobot>bot287</controlledRobot>
    <controlledRobot>bot288</controlledRobot>
    <controlledRobot>bot289</controlledRobot>
    <controlledRobot>bot290</controlledRobot>
    <controlledRobot>bot291</controlledRobot>
    <controlledRobot>bot292</controlledRobot>
    <controlledRobot>bot293</controlledRobot>
    <controlledRobot>bot294</controlledRobot>
    <controlledRobot>bot295</controlledRobot>
    <controlledRobot>bot296</controlledRobot>
    <controlledRobot>bot297</controlledRobot>
    <controlledRobot>bot298</controlledRobot>
    <controlledRobot>bot299</controlledRobot>
    <!-- The pull: 0.5 m/s towards the beacon from anywhere past 3 m, then easing off to
         nothing at 0.8 m, so that the crowd packs without crushing its inner ring. -->
    <field xsi:type="FieldCircle" minWidth="3" maxWidth="30" powStart="-0.5" powEnd="-0.5">
      <dot><position>0</position><position>0</position></dot>
    </field>
    <field xsi:type="FieldCircle" minWidth="0.8" maxWidth="2.999" powStart="0" powEnd="-0.5">
      <dot><position>0</position><position>0</position></dot>
    </field>
    <!-- The push: keep the beacon's last 0.8 m clear. -->
    <field xsi:type="FieldCircle" minWidth="0.0" maxWidth="0.8" powStart="0.6" powEnd="0.0">
      <dot><position>0</position><position>0</position></dot>
    </field>
  </strategy>

  <simulation seed="5" fieldLength="20" fieldWidth="14">
    <place entity="bot000" x="-8.57" y="-5.58" theta="2.67" />
    <place entity="bot001" x="-7.66" y="-5.60" theta="0.55" />
    <place entity="bot002" x="-6.88" y="-5.60" theta="0.82" />
    <place entity="bot003" x="-5.73" y="-5.76" theta="-1.24" />
    <place entity="bot004" x="-5.11" y="-5.48" theta="1.22" />
    <place entity="bot005" x="-4.23" y="-5.41" theta="2.92" />
    <place entity="bot006" x="-3.09" y="-5.55" theta="-2.15" />
    <place entity="bot007" x="-2.44" y="-5.59" theta="-2.77" />
    <place entity="bot008" x="-1.47" y="-5.70" theta="-2.95" />
    <place entity="bot009" x="-0.46" y="-5.62" theta="2.15" />
    <place entity="bot010" x="0.46" y="-5.54" theta="-0.00" />
    <place entity="bot011" x="1.41" y="-5.62" theta="-1.39" />
    <place entity="bot012" x="2.45" y="-5.40" theta="2.14" />
    <place entity="bot013" x="3.23" y="-5.67" theta="-1.70" />
    <place entity="bot014" x="3.97" y="-5.77" theta="1.67" />
    <place entity="bot015" x="4.91" y="-5.46" theta="-0.71" />
    <place entity="bot016" x="6.03" y="-5.46" theta="-3.14" />
    <place entity="bot017" x="6.63" y="-5.44" theta="-0.19" />
    <place entity="bot018" x="7.84" y="-5.64" theta="-2.68" />
    <place entity="bot019" x="8.60" y="-5.49" theta="-1.45" />
    <place entity="bot020" x="-8.72" y="-4.87" theta="2.92" />
    <place entity="bot021" x="-7.55" y="-4.95" theta="-1.59" />
    <place entity="bot022" x="-6.91" y="-4.98" theta="1.87" />
    <place entity="bot023" x="-5.98" y="-4.78" theta="-0.33" />
    <place entity="bot024" x="-5.07" y="-4.71" theta="-2.32" />
    <place entity="bot025" x="-3.99" y="-4.95" theta="-0.50" />
    <place entity="bot026" x="-3.26" y="-4.89" theta="2.96" />
    <place entity="bot027" x="-2.13" y="-4.88" theta="2.42" />
    <place entity="bot028" x="-1.47" y="-4.84" theta="2.23" />
    <place entity="bot029" x="-0.39" y="-4.96" theta="3.07" />
    <place entity="bot030" x="0.34" y="-4.90" theta="1.71" />
    <place entity="bot031" x="1.28" y="-4.88" theta="-2.68" />
    <place entity="bot032" x="2.09" y="-4.77" theta="-1.61" />
    <place entity="bot033" x="3.19" y="-4.85" theta="-0.29" />
    <place entity="bot034" x="4.23" y="-4.81" theta="0.47" />
    <place entity="bot035" x="5.10" y="-4.93" theta="-2.17" />
    <place entity="bot036" x="6.01" y="-4.67" theta="-1.57" />
    <place entity="bot037" x="6.63" y="-4.70" theta="2.77" />
    <place entity="bot038" x="7.53" y="-4.62" theta="2.40" />
    <place entity="bot039" x="8.59" y="-4.83" theta="-2.49" />
    <place entity="bot040" x="-8.73" y="-3.81" theta="-1.64" />
    <place entity="bot041" x="-7.57" y="-4.10" theta="2.03" />
    <place entity="bot042" x="-6.71" y="-4.08" theta="-2.04" />
    <place entity="bot043" x="-5.76" y="-4.17" theta="-1.71" />
    <place entity="bot044" x="-4.93" y="-3.86" theta="0.72" />
    <place entity="bot045" x="-4.14" y="-3.83" theta="-1.86" />
    <place entity="bot046" x="-3.34" y="-4.09" theta="-0.34" />
    <place entity="bot047" x="-2.43" y="-4.13" theta="-0.82" />
    <place entity="bot048" x="-1.32" y="-4.15" theta="-0.87" />
    <place entity="bot049" x="-0.29" y="-3.81" theta="0.99" />
    <place entity="bot050" x="0.53" y="-3.97" theta="-2.26" />
    <place entity="bot051" x="1.16" y="-4.19" theta="2.58" />
    <place entity="bot052" x="2.33" y="-3.81" theta="-3.01" />
    <place entity="bot053" x="3.20" y="-4.01" theta="1.45" />
    <place entity="bot054" x="3.98" y="-3.80" theta="-2.67" />
    <place entity="bot055" x="4.97" y="-3.91" theta="2.51" />
    <place entity="bot056" x="5.94" y="-3.92" theta="1.84" />
    <place entity="bot057" x="6.92" y="-4.06" theta="1.16" />
    <place entity="bot058" x="7.81" y="-3.85" theta="-0.52" />
    <place entity="bot059" x="8.67" y="-3.85" theta="0.46" />
    <place entity="bot060" x="-8.50" y="-3.25" theta="0.52" />
    <place entity="bot061" x="-7.61" y="-3.37" theta="0.88" />
    <place entity="bot062" x="-6.55" y="-3.05" theta="1.43" />
    <place entity="bot063" x="-5.89" y="-3.11" theta="0.51" />
    <place entity="bot064" x="-4.97" y="-3.06" theta="-2.62" />
    <place entity="bot065" x="-3.95" y="-3.39" theta="0.64" />
    <place entity="bot066" x="-3.16" y="-3.31" theta="1.25" />
    <place entity="bot067" x="-2.25" y="-3.15" theta="2.64" />
    <place entity="bot068" x="-1.45" y="-3.40" theta="-1.25" />
    <place entity="bot069" x="-0.38" y="-3.32" theta="-2.08" />
    <place entity="bot070" x="0.61" y="-3.14" theta="-0.36" />
    <place entity="bot071" x="1.51" y="-3.27" theta="1.04" />
    <place entity="bot072" x="2.13" y="-3.23" theta="1.92" />
    <place entity="bot073" x="3.32" y="-3.05" theta="-0.73" />
    <place entity="bot074" x="4.08" y="-3.27" theta="-2.29" />
    <place entity="bot075" x="4.95" y="-3.07" theta="2.19" />
    <place entity="bot076" x="5.93" y="-3.02" theta="-1.40" />
    <place entity="bot077" x="6.62" y="-3.22" theta="-1.41" />
    <place entity="bot078" x="7.54" y="-3.23" theta="0.79" />
    <place entity="bot079" x="8.55" y="-3.27" theta="2.13" />
    <place entity="bot080" x="-8.36" y="-2.42" theta="-2.67" />
    <place entity="bot081" x="-7.84" y="-2.25" theta="-2.88" />
    <place entity="bot082" x="-6.67" y="-2.37" theta="-1.20" />
    <place entity="bot083" x="-5.73" y="-2.59" theta="-2.29" />
    <place entity="bot084" x="-4.97" y="-2.59" theta="2.07" />
    <place entity="bot085" x="-4.16" y="-2.54" theta="-2.85" />
    <place entity="bot086" x="-3.10" y="-2.42" theta="0.82" />
    <place entity="bot087" x="-2.19" y="-2.28" theta="2.88" />
    <place entity="bot088" x="-1.28" y="-2.52" theta="-0.16" />
    <place entity="bot089" x="-0.58" y="-2.60" theta="-0.17" />
    <place entity="bot090" x="0.54" y="-2.53" theta="-1.43" />
    <place entity="bot091" x="1.29" y="-2.32" theta="0.13" />
    <place entity="bot092" x="2.30" y="-2.30" theta="-0.67" />
    <place entity="bot093" x="3.27" y="-2.24" theta="-2.59" />
    <place entity="bot094" x="4.22" y="-2.31" theta="-2.33" />
    <place entity="bot095" x="4.93" y="-2.35" theta="2.58" />
    <place entity="bot096" x="5.80" y="-2.37" theta="2.38" />
    <place entity="bot097" x="6.87" y="-2.22" theta="-0.23" />
    <place entity="bot098" x="7.71" y="-2.52" theta="1.39" />
    <place entity="bot099" x="8.68" y="-2.34" theta="1.37" />
    <place entity="bot100" x="-8.66" y="-1.44" theta="3.02" />
    <place entity="bot101" x="-7.46" y="-1.59" theta="1.83" />
    <place entity="bot102" x="-6.82" y="-1.44" theta="2.24" />
    <place entity="bot103" x="-5.91" y="-1.77" theta="-0.37" />
    <place entity="bot104" x="-4.93" y="-1.49" theta="-0.08" />
    <place entity="bot105" x="-4.24" y="-1.48" theta="-2.74" />
    <place entity="bot106" x="-3.03" y="-1.73" theta="-1.04" />
    <place entity="bot107" x="-2.13" y="-1.74" theta="-2.21" />
    <place entity="bot108" x="-1.34" y="-1.51" theta="2.14" />
    <place entity="bot109" x="-0.37" y="-1.42" theta="-0.05" />
    <place entity="bot110" x="0.63" y="-1.77" theta="-1.75" />
    <place entity="bot111" x="1.36" y="-1.68" theta="1.44" />
    <place entity="bot112" x="2.31" y="-1.59" theta="2.16" />
    <place entity="bot113" x="3.17" y="-1.68" theta="-0.75" />
    <place entity="bot114" x="4.19" y="-1.44" theta="-1.83" />
    <place entity="bot115" x="5.09" y="-1.41" theta="0.15" />
    <place entity="bot116" x="5.88" y="-1.72" theta="0.23" />
    <place entity="bot117" x="6.75" y="-1.56" theta="-2.97" />
    <place entity="bot118" x="7.84" y="-1.59" theta="-0.62" />
    <place entity="bot119" x="8.67" y="-1.57" theta="-0.06" />
    <place entity="bot120" x="-8.47" y="-0.97" theta="0.24" />
    <place entity="bot121" x="-7.68" y="-0.62" theta="2.66" />
    <place entity="bot122" x="-6.84" y="-0.81" theta="-2.34" />
    <place entity="bot123" x="-5.88" y="-0.67" theta="2.52" />
    <place entity="bot124" x="-4.96" y="-0.87" theta="-1.94" />
    <place entity="bot125" x="-4.00" y="-0.63" theta="-2.33" />
    <place entity="bot126" x="-3.04" y="-0.99" theta="-1.92" />
    <place entity="bot127" x="-2.36" y="-0.73" theta="-1.12" />
    <place entity="bot128" x="-1.41" y="-0.75" theta="-2.48" />
    <place entity="bot129" x="-0.36" y="-0.95" theta="0.07" />
    <place entity="bot130" x="0.35" y="-0.92" theta="0.19" />
    <place entity="bot131" x="1.32" y="-0.85" theta="-0.54" />
    <place entity="bot132" x="2.26" y="-0.94" theta="-1.86" />
    <place entity="bot133" x="3.20" y="-0.74" theta="0.19" />
    <place entity="bot134" x="4.19" y="-0.76" theta="2.24" />
    <place entity="bot135" x="4.84" y="-0.70" theta="1.95" />
    <place entity="bot136" x="6.01" y="-0.87" theta="-1.16" />
    <place entity="bot137" x="6.92" y="-0.91" theta="3.13" />
    <place entity="bot138" x="7.81" y="-0.95" theta="-1.64" />
    <place entity="bot139" x="8.64" y="-0.90" theta="-2.53" />
    <place entity="bot140" x="-8.42" y="-0.03" theta="1.82" />
    <place entity="bot141" x="-7.80" y="-0.04" theta="1.16" />
    <place entity="bot142" x="-6.94" y="-0.12" theta="1.15" />
    <place entity="bot143" x="-5.69" y="0.19" theta="-2.42" />
    <place entity="bot144" x="-4.95" y="0.10" theta="0.02" />
    <place entity="bot145" x="-3.98" y="-0.12" theta="-2.70" />
    <place entity="bot146" x="-3.31" y="-0.19" theta="0.32" />
    <place entity="bot147" x="-2.24" y="0.03" theta="-2.22" />
    <place entity="bot148" x="-1.48" y="-0.12" theta="2.14" />
    <place entity="bot149" x="-0.25" y="0.17" theta="-2.54" />
    <place entity="bot150" x="0.27" y="0.18" theta="-0.24" />
    <place entity="bot151" x="1.46" y="-0.07" theta="-0.21" />
    <place entity="bot152" x="2.26" y="-0.03" theta="0.63" />
    <place entity="bot153" x="2.96" y="0.08" theta="2.16" />
    <place entity="bot154" x="3.92" y="-0.02" theta="1.50" />
    <place entity="bot155" x="4.91" y="-0.12" theta="-2.10" />
    <place entity="bot156" x="5.86" y="-0.19" theta="2.47" />
    <place entity="bot157" x="6.87" y="0.08" theta="2.27" />
    <place entity="bot158" x="7.70" y="-0.04" theta="0.63" />
    <place entity="bot159" x="8.55" y="0.19" theta="1.92" />
    <place entity="bot160" x="-8.65" y="0.96" theta="1.54" />
    <place entity="bot161" x="-7.54" y="0.93" theta="-0.59" />
    <place entity="bot162" x="-6.59" y="0.95" theta="1.22" />
    <place entity="bot163" x="-5.74" y="0.91" theta="-0.59" />
    <place entity="bot164" x="-4.86" y="0.63" theta="-0.99" />
    <place entity="bot165" x="-4.06" y="0.60" theta="-0.91" />
    <place entity="bot166" x="-3.09" y="0.85" theta="-1.68" />
    <place entity="bot167" x="-2.07" y="0.87" theta="-1.02" />
    <place entity="bot168" x="-1.29" y="0.83" theta="0.21" />
    <place entity="bot169" x="-0.49" y="1.00" theta="0.89" />
    <place entity="bot170" x="0.53" y="0.90" theta="3.02" />
    <place entity="bot171" x="1.16" y="0.85" theta="1.50" />
    <place entity="bot172" x="2.15" y="0.76" theta="-2.82" />
    <place entity="bot173" x="3.03" y="0.75" theta="-2.52" />
    <place entity="bot174" x="3.95" y="0.96" theta="0.31" />
    <place entity="bot175" x="4.95" y="0.99" theta="0.43" />
    <place entity="bot176" x="6.05" y="0.86" theta="1.94" />
    <place entity="bot177" x="6.58" y="0.84" theta="1.63" />
    <place entity="bot178" x="7.47" y="0.97" theta="-2.14" />
    <place entity="bot179" x="8.54" y="0.67" theta="-0.03" />
    <place entity="bot180" x="-8.51" y="1.42" theta="2.80" />
    <place entity="bot181" x="-7.68" y="1.61" theta="0.61" />
    <place entity="bot182" x="-6.80" y="1.51" theta="0.97" />
    <place entity="bot183" x="-5.83" y="1.51" theta="1.36" />
    <place entity="bot184" x="-5.03" y="1.41" theta="-1.60" />
    <place entity="bot185" x="-4.23" y="1.46" theta="1.60" />
    <place entity="bot186" x="-3.19" y="1.76" theta="1.56" />
    <place entity="bot187" x="-2.43" y="1.80" theta="2.79" />
    <place entity="bot188" x="-1.52" y="1.76" theta="-0.44" />
    <place entity="bot189" x="-0.46" y="1.79" theta="-1.61" />
    <place entity="bot190" x="0.46" y="1.77" theta="1.40" />
    <place entity="bot191" x="1.34" y="1.79" theta="1.99" />
    <place entity="bot192" x="2.29" y="1.45" theta="0.78" />
    <place entity="bot193" x="3.13" y="1.48" theta="-2.81" />
    <place entity="bot194" x="4.06" y="1.45" theta="-0.36" />
    <place entity="bot195" x="5.02" y="1.58" theta="-1.49" />
    <place entity="bot196" x="5.88" y="1.57" theta="1.75" />
    <place entity="bot197" x="6.76" y="1.80" theta="2.84" />
    <place entity="bot198" x="7.74" y="1.50" theta="-2.43" />
    <place entity="bot199" x="8.71" y="1.71" theta="0.79" />
    <place entity="bot200" x="-8.61" y="2.31" theta="1.16" />
    <place entity="bot201" x="-7.62" y="2.44" theta="0.84" />
    <place entity="bot202" x="-6.65" y="2.28" theta="-1.58" />
    <place entity="bot203" x="-5.66" y="2.57" theta="2.38" />
    <place entity="bot204" x="-5.13" y="2.22" theta="-1.44" />
    <place entity="bot205" x="-4.08" y="2.45" theta="-2.50" />
    <place entity="bot206" x="-3.13" y="2.23" theta="-2.60" />
    <place entity="bot207" x="-2.18" y="2.42" theta="0.82" />
    <place entity="bot208" x="-1.40" y="2.39" theta="-1.82" />
    <place entity="bot209" x="-0.51" y="2.50" theta="2.13" />
    <place entity="bot210" x="0.28" y="2.25" theta="1.94" />
    <place entity="bot211" x="1.40" y="2.51" theta="-1.80" />
    <place entity="bot212" x="2.22" y="2.30" theta="1.95" />
    <place entity="bot213" x="3.10" y="2.46" theta="3.07" />
    <place entity="bot214" x="3.98" y="2.42" theta="1.55" />
    <place entity="bot215" x="5.12" y="2.37" theta="-0.82" />
    <place entity="bot216" x="5.69" y="2.55" theta="-2.65" />
    <place entity="bot217" x="6.58" y="2.43" theta="-0.10" />
    <place entity="bot218" x="7.72" y="2.32" theta="1.73" />
    <place entity="bot219" x="8.38" y="2.29" theta="1.02" />
    <place entity="bot220" x="-8.72" y="3.12" theta="1.41" />
    <place entity="bot221" x="-7.57" y="3.11" theta="-2.24" />
    <place entity="bot222" x="-6.81" y="3.29" theta="-0.84" />
    <place entity="bot223" x="-6.00" y="3.28" theta="0.44" />
    <place entity="bot224" x="-4.78" y="3.38" theta="2.60" />
    <place entity="bot225" x="-4.07" y="3.32" theta="-1.23" />
    <place entity="bot226" x="-3.22" y="3.16" theta="2.73" />
    <place entity="bot227" x="-2.09" y="3.10" theta="-0.87" />
    <place entity="bot228" x="-1.40" y="3.15" theta="-0.66" />
    <place entity="bot229" x="-0.49" y="3.08" theta="0.40" />
    <place entity="bot230" x="0.57" y="3.22" theta="2.11" />
    <place entity="bot231" x="1.38" y="3.07" theta="1.63" />
    <place entity="bot232" x="2.40" y="3.11" theta="-3.00" />
    <place entity="bot233" x="3.16" y="3.22" theta="0.42" />
    <place entity="bot234" x="4.24" y="3.26" theta="1.91" />
    <place entity="bot235" x="4.78" y="3.22" theta="1.81" />
    <place entity="bot236" x="5.68" y="3.03" theta="1.49" />
    <place entity="bot237" x="6.91" y="3.03" theta="0.84" />
    <place entity="bot238" x="7.51" y="3.30" theta="0.94" />
    <place entity="bot239" x="8.45" y="3.09" theta="1.67" />
    <place entity="bot240" x="-8.54" y="4.11" theta="-0.66" />
    <place entity="bot241" x="-7.71" y="4.19" theta="1.08" />
    <place entity="bot242" x="-6.75" y="4.01" theta="1.39" />
    <place entity="bot243" x="-5.77" y="4.17" theta="-0.56" />
    <place entity="bot244" x="-4.82" y="4.07" theta="2.22" />
    <place entity="bot245" x="-3.93" y="4.13" theta="2.44" />
    <place entity="bot246" x="-2.97" y="4.06" theta="0.15" />
    <place entity="bot247" x="-2.17" y="4.12" theta="-0.49" />
    <place entity="bot248" x="-1.38" y="3.86" theta="1.52" />
    <place entity="bot249" x="-0.25" y="3.95" theta="-2.09" />
    <place entity="bot250" x="0.33" y="3.97" theta="-1.31" />
    <place entity="bot251" x="1.54" y="3.82" theta="-1.20" />
    <place entity="bot252" x="2.10" y="4.06" theta="1.73" />
    <place entity="bot253" x="3.02" y="3.82" theta="-0.26" />
    <place entity="bot254" x="4.08" y="4.16" theta="-2.91" />
    <place entity="bot255" x="4.79" y="3.87" theta="-1.78" />
    <place entity="bot256" x="5.74" y="4.09" theta="0.60" />
    <place entity="bot257" x="6.64" y="3.87" theta="-1.38" />
    <place entity="bot258" x="7.52" y="4.10" theta="-1.18" />
    <place entity="bot259" x="8.57" y="4.13" theta="-0.13" />
    <place entity="bot260" x="-8.65" y="4.95" theta="2.60" />
    <place entity="bot261" x="-7.71" y="4.82" theta="2.87" />
    <place entity="bot262" x="-6.76" y="4.69" theta="-2.83" />
    <place entity="bot263" x="-5.67" y="4.92" theta="-0.72" />
    <place entity="bot264" x="-4.94" y="4.81" theta="-1.42" />
    <place entity="bot265" x="-3.85" y="4.86" theta="-1.65" />
    <place entity="bot266" x="-3.35" y="4.79" theta="-0.81" />
    <place entity="bot267" x="-2.13" y="4.89" theta="0.67" />
    <place entity="bot268" x="-1.49" y="4.66" theta="-1.12" />
    <place entity="bot269" x="-0.55" y="4.95" theta="0.10" />
    <place entity="bot270" x="0.50" y="5.00" theta="-1.47" />
    <place entity="bot271" x="1.36" y="4.66" theta="1.70" />
    <place entity="bot272" x="2.05" y="4.93" theta="2.18" />
    <place entity="bot273" x="3.28" y="4.63" theta="-1.45" />
    <place entity="bot274" x="4.14" y="4.64" theta="-0.13" />
    <place entity="bot275" x="4.94" y="4.98" theta="0.54" />
    <place entity="bot276" x="5.99" y="4.72" theta="1.82" />
    <place entity="bot277" x="6.72" y="4.97" theta="-2.57" />
    <place entity="bot278" x="7.78" y="4.68" theta="0.27" />
    <place entity="bot279" x="8.56" y="4.66" theta="2.09" />
    <place entity="bot280" x="-8.63" y="5.52" theta="-2.66" />
    <place entity="bot281" x="-7.73" y="5.59" theta="1.35" />
    <place entity="bot282" x="-6.81" y="5.67" theta="-2.48" />
    <place entity="bot283" x="-5.89" y="5.58" theta="2.93" />
    <place entity="bot284" x="-4.82" y="5.66" theta="-3.06" />
    <place entity="bot285" x="-4.10" y="5.68" theta="-1.65" />
    <place entity="bot286" x="-3.12" y="5.58" theta="-3.08" />
    <place entity="bot287" x="-2.05" y="5.72" theta="-1.84" />
    <place entity="bot288" x="-1.30" y="5.52" theta="-0.78" />
    <place entity="bot289" x="-0.43" y="5.52" theta="-1.02" />
    <place entity="bot290" x="0.41" y="5.67" theta="-1.53" />
    <place entity="bot291" x="1.23" y="5.69" theta="-1.07" />
    <place entity="bot292" x="2.43" y="5.63" theta="1.41" />
    <place entity="bot293" x="3.08" y="5.73" theta="-2.56" />
    <place entity="bot294" x="3.91" y="5.44" theta="1.12" />
    <place entity="bot295" x="5.03" y="5.47" theta="-0.61" />
    <place entity="bot296" x="5.98" y="5.64" theta="-2.58" />
    <place entity="bot297" x="6.64" y="5.46" theta="-2.36" />
    <place entity="bot298" x="7.61" y="5.43" theta="2.64" />
    <place entity="bot299" x="8.52" y="5.60" theta="0.93" />
  </simulation>
</application>
