<?xml version="1.0" encoding="UTF-8"?>
<application name="broken" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <sensor xsi:type="GlobalPositionSensor" id="vision" />
  <entity xsi:type="Entity" id="ball" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="striker" positionId="vision" />
  <strategy xsi:type="PotentialFieldsStrategy" id="chase">
    <controlledRobot>striker</controlledRobot>
    <field xsi:type="FieldCircel" minWidth="0.15" maxWidth="0.999" powStart="-0.1" powEnd="-1.2">
      <dot><id>ball</id></dot>
    </field>
  </strategy>
</application>
