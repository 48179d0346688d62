<?xml version="1.0" encoding="UTF-8"?>
<!-- grSim's blue robot 0 driven to a point, in a closed loop with grSim's own vision. The
     README's "grSim" paragraph shows how to run it against a running grSim; `easyrobots sim`
     runs it in the built-in simulator instead (the GrSimController is then replaced). -->
<application name="grsim" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
             staleAfter="250ms" commandTimeout="500ms">

  <!-- grSim's commands port, 127.0.0.1:20011 (the defaults, written out). -->
  <physicalController xsi:type="GrSimController" id="grsim" address="127.0.0.1" port="20011"
                      protocol="grsim" />

  <!-- grSim's vision output: SSL-Vision packets to multicast 224.5.23.2, port 10020. -->
  <sensor xsi:type="SslVisionClient" id="vision" address="224.5.23.2" port="10020"
          confidence="0.9" period="16ms">
    <track entity="blue0" team="blue" robot="0" />
  </sensor>

  <!-- grSim's default robot: wheels at gamma = 60, 135, 225, 300 degrees, d = 0.09 m, radius
       0.027 m, in grSim's order (wheel1..wheel4). grSim turns wheel i at
       (d*omega - vx*sin(gamma) + vy*cos(gamma)) / r, which is our omni wheel (alpha = pi/2)
       with beta = gamma + pi (here reduced below 2 pi: 240, 315, 45, 120 degrees). -->
  <entity xsi:type="OmnidirectionalRobot" id="blue0" positionId="vision" maxwheelrotation="2.0">
    <physicalRobot xsi:type="GrSimRobot" physicalControllerId="grsim" team="blue" robot="0"
                   mode="wheels" />
    <maxspeed>1.0</maxspeed>
    <maxspeed>1.0</maxspeed>
    <maxspeed>2.0</maxspeed>
    <wheel gamma="1.0471976" beta="4.1887902" alpha="1.5707963" d="0.09" radius="0.027" />
    <wheel gamma="2.3561945" beta="5.4977871" alpha="1.5707963" d="0.09" radius="0.027" />
    <wheel gamma="3.9269908" beta="0.7853982" alpha="1.5707963" d="0.09" radius="0.027" />
    <wheel gamma="5.2359878" beta="2.0943951" alpha="1.5707963" d="0.09" radius="0.027" />
  </entity>

  <!-- To the point (1, 0.5) m in grSim's field coordinates: full speed from afar, slowing
       inside 0.6 m, and stopped within 3 cm. -->
  <strategy xsi:type="PotentialFieldsStrategy" id="toPoint" period="16ms">
    <controlledRobot>blue0</controlledRobot>
    <field xsi:type="FieldCircle" minWidth="0.6" maxWidth="20" powStart="-1.0" powEnd="-1.0">
      <dot><position>1.0</position><position>0.5</position></dot>
    </field>
    <field xsi:type="FieldCircle" minWidth="0.03" maxWidth="0.599" powStart="-0.05" powEnd="-1.0">
      <dot><position>1.0</position><position>0.5</position></dot>
    </field>
  </strategy>

  <simulation seed="3" fieldLength="9" fieldWidth="6">
    <place entity="blue0" x="-2" y="-1" theta="0.8" />
    <vision sensor="vision" noise="0.002" angleNoise="0.005" latency="10" dropRate="0.02" />
  </simulation>
</application>
