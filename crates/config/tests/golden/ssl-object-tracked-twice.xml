<?xml version="1.0" encoding="UTF-8"?>
<application name="broken" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <entity xsi:type="AbstractRobot" id="idRobot1" positionId="ssl" />
  <entity xsi:type="AbstractRobot" id="idRobot2" positionId="ssl" />
  <sensor xsi:type="SslVisionClient" id="ssl" address="224.5.23.2" port="10006">
    <track entity="idRobot1" team="blue" robot="3" />
    <track entity="idRobot2" team="blue" robot="3" />
  </sensor>
</application>
