<?xml version="1.0" encoding="UTF-8"?>
<!-- chase.xml with its positions from SSL-Vision over the network: blue robot 0 is the
     striker. The README's "Real time and network vision" shows how to run it against a
     simulation that sends its vision as SSL-Vision would. -->
<application name="ssl-chase" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
             staleAfter="250ms" commandTimeout="500ms">

  <!-- The SSL-Vision default: multicast group 224.5.23.2, port 10006, on the default interface
       (and loopback, so a sender on this machine is heard). -->
  <sensor xsi:type="SslVisionClient" id="vision" confidence="0.9" period="16ms">
    <track entity="striker" team="blue" robot="0" />
    <track entity="ball" ball="true" />
  </sensor>

  <entity xsi:type="Entity" id="ball" positionId="vision" />

  <!-- Wheels 120 degrees apart, axles along their radius (beta = gamma), rollers across (alpha = pi/2). -->
  <entity xsi:type="OmnidirectionalRobot" id="striker" positionId="vision" maxwheelrotation="2.0">
    <maxspeed>1.5</maxspeed>
    <maxspeed>1.5</maxspeed>
    <maxspeed>3.0</maxspeed>
    <wheel gamma="0.0" beta="0.0" alpha="1.5707963" d="0.08" radius="0.03" />
    <wheel gamma="2.0943951" beta="2.0943951" alpha="1.5707963" d="0.08" radius="0.03" />
    <wheel gamma="4.1887902" beta="4.1887902" alpha="1.5707963" d="0.08" radius="0.03" />
  </entity>

  <strategy xsi:type="PotentialFieldsStrategy" id="chaseBall" period="16ms">
    <controlledRobot>striker</controlledRobot>
    <referencedEntity>ball</referencedEntity>
    <!-- Far from the ball: full speed towards it. -->
    <field xsi:type="FieldCircle" minWidth="1.0" maxWidth="20" powStart="-1.2" powEnd="-1.2">
      <dot><id>ball</id></dot>
    </field>
    <!-- Close to it: slow down, and stop 0.15 m from its centre (just short of touching). -->
    <field xsi:type="FieldCircle" minWidth="0.15" maxWidth="0.999" powStart="-0.1" powEnd="-1.2">
      <dot><id>ball</id></dot>
    </field>
    <!-- Walls (9 m x 6 m field): each line runs with the field on its left; angle pi/2 pushes inwards. -->
    <field xsi:type="FieldSemiPlane" angle="1.5707963" minWidth="0" maxWidth="0.4" powStart="1.5" powEnd="0">
      <dot><position>-4.5</position><position>-3</position></dot>
      <dot><position>4.5</position><position>-3</position></dot>
    </field>
    <field xsi:type="FieldSemiPlane" angle="1.5707963" minWidth="0" maxWidth="0.4" powStart="1.5" powEnd="0">
      <dot><position>4.5</position><position>-3</position></dot>
      <dot><position>4.5</position><position>3</position></dot>
    </field>
    <field xsi:type="FieldSemiPlane" angle="1.5707963" minWidth="0" maxWidth="0.4" powStart="1.5" powEnd="0">
      <dot><position>4.5</position><position>3</position></dot>
      <dot><position>-4.5</position><position>3</position></dot>
    </field>
    <field xsi:type="FieldSemiPlane" angle="1.5707963" minWidth="0" maxWidth="0.4" powStart="1.5" powEnd="0">
      <dot><position>-4.5</position><position>3</position></dot>
      <dot><position>-4.5</position><position>-3</position></dot>
    </field>
  </strategy>

  <simulation seed="7" fieldLength="9" fieldWidth="6">
    <place entity="striker" x="-3" y="-2" theta="0.5" />
    <!-- The ball is kicked at the start: it rolls to the right-hand wall, bounces off it and
         comes to rest by the wall, where the wall's field holds the striker back from it. -->
    <place entity="ball" x="2" y="1.5" vx="1.5" vy="1.2" />
    <vision sensor="vision" noise="0.002" angleNoise="0.005" latency="10" dropRate="0.02" />
  </simulation>
</application>
