<?xml version="1.0" encoding="UTF-8"?>
<application xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <sensor xsi:type="GlobalPositionSensor" id="vision" period="33" />
  <entity xsi:type="AbstractRobot" id="robot1" positionId="vision" />
  <entity xsi:type="Entity" id="ball" positionId="vision" />
  <strategy xsi:type="PotentialFieldsStrategy" id="chase">
    <controlledRobot>robot1</controlledRobot>
    <field xsi:type="FieldCircle" minWidht="0.5" maxWidth="5" powStart="-1" powEnd="-1">
      <dot><id>ball</id></dot>
    </field>
  </strategy>
</application>
