<?xml version="1.0" encoding="UTF-8"?>
<application name="broken" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <sensor xsi:type="GlobalPositionSensor" id="vision" period="33" />
  <entity xsi:type="AbstractRobot" id="robot1" positionId="vision" />
  <strategy xsi:type="PotentialFieldsStrategy" id="wall">
    <controlledRobot>robot1</controlledRobot>
    <field xsi:type="FieldSemiPlane" angle="1.5708" minWidth="0" maxWidth="0.3" powStart="1" powEnd="0">
      <dot><position>2</position><position>1</position></dot>
      <dot><position>2.0</position><position>1.0</position></dot>
    </field>
  </strategy>
</application>
